//! Sliding mode control with fixed and fuzzy gain schedulers.
