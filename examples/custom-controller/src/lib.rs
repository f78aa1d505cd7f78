//! A PD controller with gravity compensation, defined outside the workspace crates.
