//! The rigid-body Stewart platform of SPEC §2: M(q) q̈ + C(q,q̇) q̇ + G = Jᵀ τ + Tᵀ w_d.
//!
//! With a [`Payload`] (SPEC §9) the body's centre of mass sits at P + r, r = R c, with the
//! inertia I_A = R I_c Rᵀ about it. Writing the twist at P as V = [v; ω] = T q̇,
//! T = blockdiag(I₃, E), Newton's law for the centre of mass, m(v̇ + α × r + ω × (ω × r)) = F,
//! and Euler's law about P, I_A α + ω × I_A ω + r × m a_c = N_P, give
//! M_P V̇ + b_P + G_P = W with
//!
//! - M_P = [[m I, −m[r]ₓ], [m[r]ₓ, I_P]], I_P = I_A − m[r]ₓ²;
//! - b_P = [m ω × (ω × r); ω × I_A ω + m r × (ω × (ω × r))];
//! - G_P = [m g ẑ; m g r × ẑ] (gravity acts at the centre of mass);
//! - W = J₁ᵀ τ + w_d (legs and disturbance wrench at P).
//!
//! With V̇ = T q̈ + Ṫ q̇, Ṫ = blockdiag(0, Ė): M(q) = Tᵀ M_P T, C q̇ = Tᵀ(M_P Ṫ q̇ + b_P),
//! G = Tᵀ G_P. With c = 0 these reduce to the SPEC §2 terms; without a payload the plant keeps
//! the SPEC §2 code path unchanged.

use crate::disturbance::DisturbanceSchedule;
use crate::errors::DynamicsError;
use crate::params::{Payload, RigidBodyParams};
use crate::plant::Plant;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use stewart_kinematics::{EulerTrig, Geometry, Legs};

/// Length of the platform state [q, q̇].
pub const STATE_DIM: usize = 12;

/// The q-space model terms at one state (the controller's nominal model, SPEC §3).
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsTerms {
    /// M(q) = blockdiag(m I₃, Eᵀ I_A E) (with a payload: Tᵀ M_P T, see the module docs).
    pub mass: Matrix6<f64>,
    /// C(q, q̇) q̇ = [0; Eᵀ(I_A Ė η̇ + ω × I_A ω)] (with a payload: Tᵀ(M_P Ṫ q̇ + b_P)).
    pub coriolis: Vector6<f64>,
    /// G = [0, 0, m g, 0, 0, 0] (with a payload: Tᵀ G_P, gravity at the centre of mass).
    pub gravity: Vector6<f64>,
    /// J(q) = J₁·blockdiag(I₃, E), so the actuators contribute Jᵀ τ.
    pub jacobian: Matrix6<f64>,
    /// The legs at q.
    pub legs: Legs,
}

/// The 6-DoF platform with massless legs and frictionless joints, SPEC §2.
#[derive(Debug, Clone, PartialEq)]
pub struct StewartPlatform {
    geometry: Geometry,
    params: RigidBodyParams,
    force_limit: f64,
    disturbance: DisturbanceSchedule,
    inertia_inv: Vector3<f64>,
    payload: Option<PayloadBody>,
}

/// A validated payload with I_c⁻¹ precomputed.
#[derive(Debug, Clone, PartialEq)]
struct PayloadBody {
    payload: Payload,
    inertia_inv: Matrix3<f64>,
}

/// [v]ₓ, the cross-product matrix: [v]ₓ u = v × u.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

fn vec6(s: &[f64]) -> Vector6<f64> {
    Vector6::from_column_slice(s)
}

fn check_len(what: &'static str, expected: usize, actual: usize) -> Result<(), DynamicsError> {
    if expected == actual {
        Ok(())
    } else {
        Err(DynamicsError::DimensionMismatch {
            what,
            expected,
            actual,
        })
    }
}

fn check_state(state: &[f64]) -> Result<(), DynamicsError> {
    match state.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DynamicsError::NonFiniteState {
            index,
            value: state[index],
        }),
        None => Ok(()),
    }
}

impl StewartPlatform {
    /// A platform; validates the parameters and the force limit (> 0, +∞ allowed for no saturation).
    pub fn new(
        geometry: Geometry,
        params: RigidBodyParams,
        force_limit: f64,
        disturbance: DisturbanceSchedule,
    ) -> Result<Self, DynamicsError> {
        params.validate()?;
        if force_limit.is_nan() || force_limit <= 0.0 {
            return Err(DynamicsError::InvalidForceLimit { force_limit });
        }
        let inertia_inv = params.inertia.map(|i| 1.0 / i);
        Ok(Self {
            geometry,
            params,
            force_limit,
            disturbance,
            inertia_inv,
            payload: None,
        })
    }

    /// The same platform carrying `payload` (SPEC §9): the centre of mass at P + R c and the
    /// full inertia I_c about it, which replaces the principal moments of the parameters. The
    /// general spatial-inertia terms are used from then on, even for c = 0.
    pub fn with_payload(mut self, payload: Payload) -> Result<Self, DynamicsError> {
        let payload = payload.validate()?;
        let inertia_inv =
            payload
                .inertia
                .try_inverse()
                .ok_or(DynamicsError::InertiaNotPositiveDefinite {
                    smallest_eigenvalue: 0.0,
                })?;
        self.payload = Some(PayloadBody {
            payload,
            inertia_inv,
        });
        Ok(self)
    }

    /// The payload, if one was given (otherwise the centre of mass is at P).
    pub fn payload(&self) -> Option<&Payload> {
        self.payload.as_ref().map(|b| &b.payload)
    }

    /// The SPEC §2 platform: paper geometry and parameters, |τᵢ| ≤ 100 N, no disturbance.
    pub fn paper() -> Self {
        Self::new(
            Geometry::paper(),
            RigidBodyParams::paper(),
            100.0,
            DisturbanceSchedule::none(),
        )
        .expect("the SPEC §2 platform is valid")
    }

    /// The joint geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// Mass, inertia and gravity.
    pub fn params(&self) -> &RigidBodyParams {
        &self.params
    }

    /// Actuator limit |τᵢ| ≤ force_limit, N.
    pub fn force_limit(&self) -> f64 {
        self.force_limit
    }

    /// The disturbance schedule.
    pub fn disturbance(&self) -> &DisturbanceSchedule {
        &self.disturbance
    }

    /// Replaces the disturbance schedule (e.g. to run another scenario with the same plant).
    pub fn set_disturbance(&mut self, disturbance: DisturbanceSchedule) {
        self.disturbance = disturbance;
    }

    /// I_A = R I_B Rᵀ.
    fn inertia_frame_a(&self, r: &Matrix3<f64>) -> Matrix3<f64> {
        r * Matrix3::from_diagonal(&self.params.inertia) * r.transpose()
    }

    /// M(q), C(q,q̇)q̇, G, J(q) and the legs, SPEC §2 dynamics.
    pub fn terms(
        &self,
        q: &Vector6<f64>,
        qd: &Vector6<f64>,
    ) -> Result<DynamicsTerms, DynamicsError> {
        check_state(q.as_slice())?;
        check_state(qd.as_slice()).map_err(|e| match e {
            DynamicsError::NonFiniteState { index, value } => DynamicsError::NonFiniteState {
                index: index + 6,
                value,
            },
            other => other,
        })?;
        let eta = Vector3::new(q[3], q[4], q[5]);
        let eta_d = Vector3::new(qd[3], qd[4], qd[5]);
        let trig = EulerTrig::new(&eta);
        let r = trig.rotation();
        let legs = self.geometry.legs_at(&Vector3::new(q[0], q[1], q[2]), &r)?;
        let jacobian = self.geometry.jacobian_from_legs(&legs, &eta);
        let e = trig.rate_map();
        let e_dot = trig.rate_map_dot(&eta_d);
        if let Some(body) = &self.payload {
            return Ok(Self::payload_terms(
                body,
                &self.params,
                &r,
                &e,
                &e_dot,
                &eta_d,
                jacobian,
                legs,
            ));
        }
        let inertia = self.inertia_frame_a(&r);
        let omega = e * eta_d;
        let m = self.params.mass;
        let mut mass = Matrix6::zeros();
        mass.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        mass.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(e.transpose() * inertia * e));
        let rot = e.transpose() * (inertia * (e_dot * eta_d) + omega.cross(&(inertia * omega)));
        let coriolis = Vector6::new(0.0, 0.0, 0.0, rot[0], rot[1], rot[2]);
        let gravity = Vector6::new(0.0, 0.0, m * self.params.gravity, 0.0, 0.0, 0.0);
        Ok(DynamicsTerms {
            mass,
            coriolis,
            gravity,
            jacobian,
            legs,
        })
    }

    /// The general spatial-inertia terms of a payload body (see the module documentation).
    #[allow(clippy::too_many_arguments)]
    fn payload_terms(
        body: &PayloadBody,
        params: &RigidBodyParams,
        r: &Matrix3<f64>,
        e: &Matrix3<f64>,
        e_dot: &Matrix3<f64>,
        eta_d: &Vector3<f64>,
        jacobian: Matrix6<f64>,
        legs: Legs,
    ) -> DynamicsTerms {
        let m = params.mass;
        let arm = r * body.payload.com_offset;
        let sk = skew(&arm);
        let inertia_a = r * body.payload.inertia * r.transpose();
        let inertia_p = inertia_a - sk * sk * m;
        let omega = e * eta_d;
        let mut mass = Matrix6::zeros();
        mass.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        let coupling = e.transpose() * sk * m;
        mass.fixed_view_mut::<3, 3>(3, 0).copy_from(&coupling);
        mass.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&coupling.transpose());
        mass.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(e.transpose() * inertia_p * e));
        let alpha_bias = e_dot * eta_d;
        let centripetal = omega.cross(&omega.cross(&arm)) * m;
        let force = centripetal - sk * alpha_bias * m;
        let moment = e.transpose()
            * (inertia_p * alpha_bias
                + omega.cross(&(inertia_a * omega))
                + arm.cross(&centripetal));
        let coriolis = Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        let weight = m * params.gravity;
        let g_moment = e.transpose() * arm.cross(&Vector3::z()) * weight;
        let gravity = Vector6::new(0.0, 0.0, weight, g_moment.x, g_moment.y, g_moment.z);
        DynamicsTerms {
            mass,
            coriolis,
            gravity,
            jacobian,
            legs,
        }
    }

    /// Generalised acceleration q̈ for applied (already saturated) leg forces τ and a wrench w_d.
    ///
    /// Solves M q̈ = Jᵀτ + Tᵀw_d − C q̇ − G through its two blocks: p̈ = f/m − g ẑ and, with
    /// ω̇ from the Euler equation I_A ω̇ + ω × I_A ω = n (evaluated in the platform frame),
    /// η̈ = E⁻¹(ω̇ − Ė η̇). This is the same equation: the rotational rows of M q̈ + C q̇ are
    /// Eᵀ(I_A(E η̈ + Ė η̇) + ω × I_A ω) and those of Jᵀτ + Tᵀw_d are Eᵀ n.
    #[inline]
    pub fn acceleration(
        &self,
        q: &Vector6<f64>,
        qd: &Vector6<f64>,
        tau: &Vector6<f64>,
        wrench: &Vector6<f64>,
    ) -> Result<Vector6<f64>, DynamicsError> {
        let eta_d = Vector3::new(qd[3], qd[4], qd[5]);
        let trig = EulerTrig::new(&Vector3::new(q[3], q[4], q[5]));
        let r = trig.rotation();
        let legs = self.geometry.legs_at(&Vector3::new(q[0], q[1], q[2]), &r)?;
        let mut force = Vector3::new(wrench[0], wrench[1], wrench[2]);
        let mut moment = Vector3::new(wrench[3], wrench[4], wrench[5]);
        for i in 0..6 {
            let f = legs.units[i] * tau[i];
            force += f;
            moment += legs.arms[i].cross(&f);
        }
        if let Some(body) = &self.payload {
            return self.payload_acceleration(body, &trig, &r, &eta_d, &force, &moment);
        }
        let m = self.params.mass;
        let p_dd = Vector3::new(force.x / m, force.y / m, force.z / m - self.params.gravity);
        let omega = trig.omega(&eta_d);
        let omega_b = r.tr_mul(&omega);
        let moment_b = r.tr_mul(&moment);
        let h_b = self.params.inertia.component_mul(&omega_b);
        let omega_b_dot = (moment_b - omega_b.cross(&h_b)).component_mul(&self.inertia_inv);
        let omega_dot = r * omega_b_dot;
        let eta_dd = trig.rate_map_solve(&(omega_dot - trig.rate_map_dot(&eta_d) * eta_d))?;
        Ok(Vector6::new(
            p_dd.x, p_dd.y, p_dd.z, eta_dd.x, eta_dd.y, eta_dd.z,
        ))
    }

    /// q̈ of a payload body under the external force and moment about P (legs and disturbance).
    ///
    /// Euler's law about the centre of mass, I_A α + ω × I_A ω = N_P − r × F (gravity has no
    /// moment there), gives α; Newton's law m a_c = F − m g ẑ gives
    /// v̇ = a_c − α × r − ω × (ω × r); then η̈ = E⁻¹(α − Ė η̇).
    #[inline]
    fn payload_acceleration(
        &self,
        body: &PayloadBody,
        trig: &EulerTrig,
        r: &Matrix3<f64>,
        eta_d: &Vector3<f64>,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
    ) -> Result<Vector6<f64>, DynamicsError> {
        let m = self.params.mass;
        let arm = r * body.payload.com_offset;
        let omega = trig.omega(eta_d);
        let omega_b = r.tr_mul(&omega);
        let moment_b = r.tr_mul(&(moment - arm.cross(force)));
        let h_b = body.payload.inertia * omega_b;
        let alpha = r * (body.inertia_inv * (moment_b - omega_b.cross(&h_b)));
        let a_c = Vector3::new(force.x / m, force.y / m, force.z / m - self.params.gravity);
        let p_dd = a_c - alpha.cross(&arm) - omega.cross(&omega.cross(&arm));
        let eta_dd = trig.rate_map_solve(&(alpha - trig.rate_map_dot(eta_d) * eta_d))?;
        Ok(Vector6::new(
            p_dd.x, p_dd.y, p_dd.z, eta_dd.x, eta_dd.y, eta_dd.z,
        ))
    }

    /// Clamps one commanded force to ±force_limit.
    #[inline]
    fn clamp(&self, tau: f64) -> f64 {
        tau.clamp(-self.force_limit, self.force_limit)
    }
}

impl Plant for StewartPlatform {
    fn state_dim(&self) -> usize {
        STATE_DIM
    }

    fn input_dim(&self) -> usize {
        6
    }

    fn output_dim(&self) -> usize {
        6
    }

    /// ẋ = [q̇, q̈] with the commanded forces saturated and w_d(t) applied, SPEC §2.
    fn derivative(
        &self,
        t: f64,
        state: &[f64],
        input: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        check_len("state", STATE_DIM, state.len())?;
        check_len("input", 6, input.len())?;
        check_len("derivative output", STATE_DIM, out.len())?;
        if !t.is_finite() {
            return Err(DynamicsError::NonFiniteTime { t });
        }
        check_state(state)?;
        if let Some(index) = input.iter().position(|v| !v.is_finite()) {
            return Err(DynamicsError::NonFiniteInput {
                index,
                value: input[index],
            });
        }
        let q = vec6(&state[..6]);
        let qd = vec6(&state[6..]);
        let tau = Vector6::from_fn(|i, _| self.clamp(input[i]));
        let wrench = self.disturbance.wrench(t);
        let qdd = self.acceleration(&q, &qd, &tau, &wrench)?;
        if let Some(index) = qdd.iter().position(|v| !v.is_finite()) {
            return Err(DynamicsError::NonFiniteDerivative {
                index: index + 6,
                value: qdd[index],
                t,
            });
        }
        out[..6].copy_from_slice(&state[6..]);
        out[6..].copy_from_slice(qdd.as_slice());
        Ok(())
    }

    fn saturate(&self, input: &[f64], applied: &mut [f64]) {
        for (a, u) in applied.iter_mut().zip(input) {
            *a = self.clamp(*u);
        }
    }

    /// The six leg lengths lᵢ(q), m.
    fn measure(&self, _t: f64, state: &[f64], out: &mut [f64]) -> Result<(), DynamicsError> {
        check_len("state", STATE_DIM, state.len())?;
        check_len("measurement output", 6, out.len())?;
        check_state(state)?;
        let legs = self.geometry.legs(&vec6(&state[..6]))?;
        out.copy_from_slice(legs.lengths.as_slice());
        Ok(())
    }
}
