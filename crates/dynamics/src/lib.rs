//! The `Plant` trait, the rigid-body Stewart platform model, disturbances and integrators.
