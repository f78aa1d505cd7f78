//! The platform's dynamics written linear in its inertial parameters (the identification
//! regressor) and in its leg-friction coefficients.
//!
//! The body's 10 inertial parameters, all in the platform frame B:
//! π = [m, h_x, h_y, h_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz] with h = m c (first moment about
//! P) and I_P = I_c − m[c]ₓ² the inertia about P (the parallel-axis theorem), which keeps the
//! equations linear in π. In B, with v̇ = p̈, α = E η̈ + Ė η̇, ω = E η̇ rotated into B
//! (v̇_B = Rᵀ v̇, …, g_B = Rᵀ g ẑ), the Newton–Euler equations of the body at P are
//!
//! - force:  m (v̇_B + g_B) + (α_B × h) + ω_B × (ω_B × h) = Rᵀ F,
//! - moment about P: I_P α_B + ω_B × I_P ω_B + h × (v̇_B + g_B) = Rᵀ N_P,
//!
//! so that the wrench at P in frame A is W = blockdiag(R, R) Y_B(q, q̇, q̈) π =
//! [`wrench_regressor`]·π, and in the plant's generalised coordinates
//! M q̈ + C q̇ + G = Tᵀ W = [`regressor`]·π (T = blockdiag(I₃, E)).
//!
//! Leg friction: the net force of leg i is fᵢ − bᵢ l̇ᵢ − f_cᵢ tanh(l̇ᵢ/v_s), so with the
//! friction moved to the left, W_legs = J₁ᵀ f = Y π + J₁ᵀ diag(l̇) b + J₁ᵀ diag(tanh(l̇/v_s)) f_c
//! − w_d: [`friction_regressor`] holds the 12 columns [J₁ᵀ diag(l̇), J₁ᵀ diag(tanh(l̇/v_s))].

use crate::errors::DynamicsError;
use crate::params::Payload;
use nalgebra::{Matrix3, SMatrix, Vector3, Vector6};
use stewart_kinematics::{EulerTrig, Geometry, Legs};

/// Number of inertial parameters of a rigid body, π ∈ ℝ¹⁰.
pub const INERTIAL_PARAMETERS: usize = 10;

/// Number of friction parameters of the six legs: b₁…b₆ then f_c1…f_c6.
pub const FRICTION_PARAMETERS: usize = 12;

/// Names of the entries of π, in order (h = m c, I about P, platform frame).
pub const INERTIAL_PARAMETER_NAMES: [&str; INERTIAL_PARAMETERS] = [
    "m", "m*cx", "m*cy", "m*cz", "Ixx_P", "Ixy_P", "Ixz_P", "Iyy_P", "Iyz_P", "Izz_P",
];

/// Names of the friction parameters, in order.
pub const FRICTION_PARAMETER_NAMES: [&str; FRICTION_PARAMETERS] = [
    "b1", "b2", "b3", "b4", "b5", "b6", "fc1", "fc2", "fc3", "fc4", "fc5", "fc6",
];

/// The 6×10 regressor of the inertial parameters.
pub type InertialRegressor = SMatrix<f64, 6, INERTIAL_PARAMETERS>;

/// The 6×12 regressor of the friction parameters.
pub type FrictionRegressor = SMatrix<f64, 6, FRICTION_PARAMETERS>;

/// The body's inertial parameters in their linear form (platform frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertialParameters {
    /// m, kg.
    pub mass: f64,
    /// h = m c, kg·m: the first moment of mass about P.
    pub first_moment: Vector3<f64>,
    /// I_P, kg·m²: the inertia about P (not about the centre of mass).
    pub inertia_p: Matrix3<f64>,
}

impl InertialParameters {
    /// The parameters of a body of mass m with the centre of mass at c and inertia I_c about it.
    pub fn from_body(mass: f64, payload: &Payload) -> Self {
        let sk = skew(&payload.com_offset);
        Self {
            mass,
            first_moment: payload.com_offset * mass,
            inertia_p: payload.inertia - sk * sk * mass,
        }
    }

    /// π as a vector, in the order of [`INERTIAL_PARAMETER_NAMES`].
    pub fn to_vector(&self) -> [f64; INERTIAL_PARAMETERS] {
        let h = &self.first_moment;
        let i = &self.inertia_p;
        [
            self.mass,
            h.x,
            h.y,
            h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 1)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }

    /// The parameters of a vector π (order of [`INERTIAL_PARAMETER_NAMES`]).
    pub fn from_vector(pi: &[f64; INERTIAL_PARAMETERS]) -> Self {
        Self {
            mass: pi[0],
            first_moment: Vector3::new(pi[1], pi[2], pi[3]),
            inertia_p: Matrix3::new(
                pi[4], pi[5], pi[6], pi[5], pi[7], pi[8], pi[6], pi[8], pi[9],
            ),
        }
    }

    /// Mass, centre of mass c = h/m and inertia about it I_c = I_P + m[c]ₓ², validated as a
    /// physical body (m > 0, I_c symmetric positive definite).
    pub fn to_body(&self) -> Result<(f64, Payload), DynamicsError> {
        let m = self.mass;
        if !(m.is_finite() && m > 0.0) {
            return Err(DynamicsError::InvalidMass { mass: m });
        }
        let c = self.first_moment / m;
        let sk = skew(&c);
        let payload = Payload {
            com_offset: c,
            inertia: self.inertia_p + sk * sk * m,
        }
        .validate()?;
        Ok((m, payload))
    }
}

/// [v]ₓ: [v]ₓ u = v × u.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// L(w) with I w = L(w)·[I_xx, I_xy, I_xz, I_yy, I_yz, I_zz] for a symmetric I.
fn inertia_map(w: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    SMatrix::<f64, 3, 6>::from_row_slice(&[
        w.x, w.y, w.z, 0.0, 0.0, 0.0, //
        0.0, w.x, 0.0, w.y, w.z, 0.0, //
        0.0, 0.0, w.x, 0.0, w.y, w.z,
    ])
}

/// The kinematic quantities of the body at one sample, in frame A.
struct Motion {
    r: Matrix3<f64>,
    omega: Vector3<f64>,
    alpha: Vector3<f64>,
    accel: Vector3<f64>,
}

fn motion(q: &Vector6<f64>, qd: &Vector6<f64>, qdd: &Vector6<f64>) -> Motion {
    let eta_d = Vector3::new(qd[3], qd[4], qd[5]);
    let eta_dd = Vector3::new(qdd[3], qdd[4], qdd[5]);
    let trig = EulerTrig::new(&Vector3::new(q[3], q[4], q[5]));
    let e = trig.rate_map();
    Motion {
        r: trig.rotation(),
        omega: e * eta_d,
        alpha: e * eta_dd + trig.rate_map_dot(&eta_d) * eta_d,
        accel: Vector3::new(qdd[0], qdd[1], qdd[2]),
    }
}

/// Y_W with W = Y_W π: the wrench at P in frame A ([force; moment about P]) that moves the body
/// with q̈ at (q, q̇) under gravity g along −z of frame A (see the module documentation).
pub fn wrench_regressor(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    gravity: f64,
) -> InertialRegressor {
    let mo = motion(q, qd, qdd);
    let rt = mo.r.transpose();
    let w = rt * mo.omega;
    let a = rt * mo.alpha;
    let lin = rt * (mo.accel + Vector3::z() * gravity);
    let sw = skew(&w);
    let mut yb = InertialRegressor::zeros();
    yb.fixed_view_mut::<3, 1>(0, 0).copy_from(&lin);
    yb.fixed_view_mut::<3, 3>(0, 1)
        .copy_from(&(skew(&a) + sw * sw));
    yb.fixed_view_mut::<3, 3>(3, 1).copy_from(&(-skew(&lin)));
    yb.fixed_view_mut::<3, 6>(3, 4)
        .copy_from(&(inertia_map(&a) + sw * inertia_map(&w)));
    let mut y = InertialRegressor::zeros();
    y.fixed_view_mut::<3, 10>(0, 0)
        .copy_from(&(mo.r * yb.fixed_view::<3, 10>(0, 0)));
    y.fixed_view_mut::<3, 10>(3, 0)
        .copy_from(&(mo.r * yb.fixed_view::<3, 10>(3, 0)));
    y
}

/// Y with M(q) q̈ + C(q,q̇) q̇ + G(q) = Y(q, q̇, q̈) π in the plant's generalised coordinates:
/// Tᵀ Y_W, T = blockdiag(I₃, E).
pub fn regressor(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    gravity: f64,
) -> InertialRegressor {
    let mut y = wrench_regressor(q, qd, qdd, gravity);
    let e = EulerTrig::new(&Vector3::new(q[3], q[4], q[5])).rate_map();
    let rot = e.transpose() * y.fixed_view::<3, 10>(3, 0);
    y.fixed_view_mut::<3, 10>(3, 0).copy_from(&rot);
    y
}

/// The friction columns in the wrench form: with l̇ = J₁ V the leg rates,
/// [J₁ᵀ diag(l̇), J₁ᵀ diag(tanh(l̇/v_s))], so that J₁ᵀ f = Y_W π + (this)·[b; f_c] − w_d.
pub fn friction_regressor(
    legs: &Legs,
    leg_rates: &Vector6<f64>,
    velocity_scale: f64,
) -> FrictionRegressor {
    let mut y = FrictionRegressor::zeros();
    for i in 0..6 {
        let u = legs.units[i];
        let m = legs.arms[i].cross(&u);
        let col = Vector6::new(u.x, u.y, u.z, m.x, m.y, m.z);
        let rate = leg_rates[i];
        y.set_column(i, &(col * rate));
        y.set_column(6 + i, &(col * (rate / velocity_scale).tanh()));
    }
    y
}

/// Legs at q and their rates l̇ = J(q) q̇.
pub fn legs_and_rates(
    geometry: &Geometry,
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
) -> Result<(Legs, Vector6<f64>), DynamicsError> {
    let eta = Vector3::new(q[3], q[4], q[5]);
    let r = EulerTrig::new(&eta).rotation();
    let legs = geometry.legs_at(&Vector3::new(q[0], q[1], q[2]), &r)?;
    let rates = geometry.jacobian_from_legs(&legs, &eta) * qd;
    Ok((legs, rates))
}

/// K with [L; H_P] = K(q, q̇) π: the linear momentum L = m v + ω × R h and the angular
/// momentum about P, H_P = R I_P Rᵀ ω + R h × v, in frame A.
///
/// With [`momentum_bias_regressor`] N: Y_W π = d/dt(K π) + N π, the wrench at P written with
/// the momentum's rate instead of the acceleration (F − m g ẑ = L̇ and
/// N_P = Ḣ_P + v × L + g R h × ẑ), so that over a period the acceleration terms integrate
/// exactly to the change of momentum.
pub fn momentum_regressor(q: &Vector6<f64>, qd: &Vector6<f64>) -> InertialRegressor {
    let mo = motion(q, qd, &Vector6::zeros());
    let v = Vector3::new(qd[0], qd[1], qd[2]);
    let w_b = mo.r.transpose() * mo.omega;
    let mut k = InertialRegressor::zeros();
    k.fixed_view_mut::<3, 1>(0, 0).copy_from(&v);
    k.fixed_view_mut::<3, 3>(0, 1)
        .copy_from(&(skew(&mo.omega) * mo.r));
    k.fixed_view_mut::<3, 3>(3, 1)
        .copy_from(&(-skew(&v) * mo.r));
    k.fixed_view_mut::<3, 6>(3, 4)
        .copy_from(&(mo.r * inertia_map(&w_b)));
    k
}

/// N with Y_W π = d/dt(K π) + N π (see [`momentum_regressor`]): gravity m g ẑ on the force
/// rows, v × (ω × R h) + g R h × ẑ on the moment rows.
pub fn momentum_bias_regressor(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    gravity: f64,
) -> InertialRegressor {
    let mo = motion(q, qd, &Vector6::zeros());
    let v = Vector3::new(qd[0], qd[1], qd[2]);
    let mut n = InertialRegressor::zeros();
    n[(2, 0)] = gravity;
    let moment = (skew(&v) * skew(&mo.omega) - skew(&Vector3::z()) * gravity) * mo.r;
    n.fixed_view_mut::<3, 3>(3, 1).copy_from(&moment);
    n
}

/// Everything the period equations need at one state, from one evaluation of the rotation:
/// K and N of [`momentum_regressor`] and [`momentum_bias_regressor`], J₁ᵀ and (with a
/// velocity scale) the friction columns of [`friction_regressor`].
#[derive(Debug, Clone, PartialEq)]
pub struct MomentumTerms {
    /// K(q, q̇).
    pub momentum: InertialRegressor,
    /// N(q, q̇).
    pub bias: InertialRegressor,
    /// J₁(q)ᵀ: leg forces to the wrench at P.
    pub j1t: nalgebra::Matrix6<f64>,
    /// The friction columns (zero without a velocity scale).
    pub friction: FrictionRegressor,
}

/// [`MomentumTerms`] at (q, q̇); `velocity_scale` = `None` skips the friction columns.
pub fn momentum_terms(
    geometry: &Geometry,
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    gravity: f64,
    velocity_scale: Option<f64>,
) -> Result<MomentumTerms, DynamicsError> {
    let eta_d = Vector3::new(qd[3], qd[4], qd[5]);
    let trig = EulerTrig::new(&Vector3::new(q[3], q[4], q[5]));
    let r = trig.rotation();
    let omega = trig.rate_map() * eta_d;
    let v = Vector3::new(qd[0], qd[1], qd[2]);
    let legs = geometry.legs_at(&Vector3::new(q[0], q[1], q[2]), &r)?;
    let w_b = r.transpose() * omega;
    let (sv, sw) = (skew(&v), skew(&omega));
    let mut k = InertialRegressor::zeros();
    k.fixed_view_mut::<3, 1>(0, 0).copy_from(&v);
    k.fixed_view_mut::<3, 3>(0, 1).copy_from(&(sw * r));
    k.fixed_view_mut::<3, 3>(3, 1).copy_from(&(-sv * r));
    k.fixed_view_mut::<3, 6>(3, 4)
        .copy_from(&(r * inertia_map(&w_b)));
    let mut n = InertialRegressor::zeros();
    n[(2, 0)] = gravity;
    n.fixed_view_mut::<3, 3>(3, 1)
        .copy_from(&((sv * sw - skew(&Vector3::z()) * gravity) * r));
    let j1t = legs.j1().transpose();
    let friction = match velocity_scale {
        Some(vs) => {
            let twist = Vector6::new(v.x, v.y, v.z, omega.x, omega.y, omega.z);
            let rates = j1t.transpose() * twist;
            friction_regressor(&legs, &rates, vs)
        }
        None => FrictionRegressor::zeros(),
    };
    Ok(MomentumTerms {
        momentum: k,
        bias: n,
        j1t,
        friction,
    })
}
