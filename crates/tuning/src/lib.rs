//! Generalised pattern search over bounded integer vectors and rule-consequent tuning problems.
