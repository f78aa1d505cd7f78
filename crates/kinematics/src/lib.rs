//! Stewart-Gough platform geometry, pose, inverse and forward kinematics, Jacobians.
