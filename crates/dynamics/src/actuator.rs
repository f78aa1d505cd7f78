//! Actuator lag and leg friction around the rigid body (SPEC §9): the platform as hardware drives it.
//!
//! State layout of [`ActuatedPlatform`]: [q(6), q̇(6)] with an ideal actuator, and
//! [q(6), q̇(6), f(6)] with a first-order one, f being the six actuator forces. The input is
//! the six commanded leg forces; the plant clamps them to ±force_limit and holds them over
//! the period.

use crate::errors::DynamicsError;
use crate::plant::Plant;
use crate::platform::{STATE_DIM, StewartPlatform};
use crate::stroke::Stroke;
use nalgebra::{Vector3, Vector6};
use stewart_kinematics::EulerTrig;
use thiserror::Error;

/// Length of the [`ActuatedPlatform`] state with a first-order actuator, [q, q̇, f].
pub const ACTUATED_STATE_DIM: usize = STATE_DIM + 6;

/// Default smooth-Coulomb velocity scale v_s, m/s.
pub const DEFAULT_VELOCITY_SCALE: f64 = 1e-3;

/// An invalid actuator or friction parameter, or holding forces that cannot be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ActuatorError {
    /// The first-order time constant is not finite and > 0.
    #[error("plant.actuator.time_constant must be finite and > 0 s, got {time_constant}")]
    InvalidTimeConstant {
        /// The value given, s.
        time_constant: f64,
    },
    /// The viscous friction coefficient is negative or not finite.
    #[error("plant.friction.viscous must be finite and >= 0 N·s/m, got {viscous}")]
    InvalidViscous {
        /// The value given, N·s/m.
        viscous: f64,
    },
    /// The Coulomb friction force is negative or not finite.
    #[error("plant.friction.coulomb must be finite and >= 0 N, got {coulomb}")]
    InvalidCoulomb {
        /// The value given, N.
        coulomb: f64,
    },
    /// The smooth-Coulomb velocity scale is not finite and > 0.
    #[error("plant.friction.velocity_scale must be finite and > 0 m/s, got {velocity_scale}")]
    InvalidVelocityScale {
        /// The value given, m/s.
        velocity_scale: f64,
    },
    /// Jᵀ(q₀) is singular, so no leg forces hold the pose.
    #[error("no static holding forces at pose {pose:?}: the Jacobian is singular")]
    SingularHoldingPose {
        /// The pose q₀.
        pose: [f64; 6],
    },
    /// The rigid-body model failed at the holding pose (bad pose, kinematic failure).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
}

impl ActuatorError {
    /// The config key path the error is about (`plant.actuator.time_constant`, ...), if any.
    pub fn key(&self) -> Option<&'static str> {
        match self {
            Self::InvalidTimeConstant { .. } => Some("plant.actuator.time_constant"),
            Self::InvalidViscous { .. } => Some("plant.friction.viscous"),
            Self::InvalidCoulomb { .. } => Some("plant.friction.coulomb"),
            Self::InvalidVelocityScale { .. } => Some("plant.friction.velocity_scale"),
            Self::SingularHoldingPose { .. } | Self::Dynamics(_) => None,
        }
    }
}

/// The actuator model: how the applied leg force follows the clamped command u.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Actuator {
    /// The applied force is the clamped command, f = u (no state).
    #[default]
    Ideal,
    /// A first-order lag ḟᵢ = (uᵢ − fᵢ)/T; f is part of the plant state.
    FirstOrder {
        /// Time constant T, s (> 0); a 5 ms servo has T = 0.005.
        time_constant: f64,
    },
}

impl Actuator {
    /// Checks the parameters (T finite and > 0).
    pub fn validate(&self) -> Result<(), ActuatorError> {
        match *self {
            Self::Ideal => Ok(()),
            Self::FirstOrder { time_constant } => {
                if time_constant.is_finite() && time_constant > 0.0 {
                    Ok(())
                } else {
                    Err(ActuatorError::InvalidTimeConstant { time_constant })
                }
            }
        }
    }

    /// Whether the actuator forces are part of the state.
    pub fn has_state(&self) -> bool {
        matches!(self, Self::FirstOrder { .. })
    }
}

/// Viscous plus smooth-Coulomb friction of each prismatic leg: b l̇ + f_c tanh(l̇/v_s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegFriction {
    viscous: f64,
    coulomb: f64,
    velocity_scale: f64,
}

impl Default for LegFriction {
    /// No friction (b = f_c = 0, v_s = 1e-3 m/s).
    fn default() -> Self {
        Self::none()
    }
}

impl LegFriction {
    /// Friction with viscous coefficient b ≥ 0 (N·s/m), Coulomb force f_c ≥ 0 (N) and
    /// velocity scale v_s > 0 (m/s) of the tanh that smooths the Coulomb term.
    pub fn new(viscous: f64, coulomb: f64, velocity_scale: f64) -> Result<Self, ActuatorError> {
        if !(viscous.is_finite() && viscous >= 0.0) {
            return Err(ActuatorError::InvalidViscous { viscous });
        }
        if !(coulomb.is_finite() && coulomb >= 0.0) {
            return Err(ActuatorError::InvalidCoulomb { coulomb });
        }
        if !(velocity_scale.is_finite() && velocity_scale > 0.0) {
            return Err(ActuatorError::InvalidVelocityScale { velocity_scale });
        }
        Ok(Self {
            viscous,
            coulomb,
            velocity_scale,
        })
    }

    /// Frictionless legs.
    pub const fn none() -> Self {
        Self {
            viscous: 0.0,
            coulomb: 0.0,
            velocity_scale: DEFAULT_VELOCITY_SCALE,
        }
    }

    /// Viscous coefficient b, N·s/m.
    pub fn viscous(&self) -> f64 {
        self.viscous
    }

    /// Coulomb force f_c, N.
    pub fn coulomb(&self) -> f64 {
        self.coulomb
    }

    /// Velocity scale v_s, m/s.
    pub fn velocity_scale(&self) -> f64 {
        self.velocity_scale
    }

    /// Whether both b and f_c are zero.
    pub fn is_none(&self) -> bool {
        self.viscous == 0.0 && self.coulomb == 0.0
    }

    /// The friction force opposing a leg moving at rate l̇, b l̇ + f_c tanh(l̇/v_s), N.
    #[inline]
    pub fn force(&self, leg_rate: f64) -> f64 {
        self.viscous * leg_rate + self.coulomb * (leg_rate / self.velocity_scale).tanh()
    }
}

/// The static leg forces that hold the body at rest at q₀ against gravity: Jᵀ(q₀) f = G(q₀).
///
/// The result is not clamped to the force limit.
pub fn holding_forces(
    body: &StewartPlatform,
    q0: &Vector6<f64>,
) -> Result<Vector6<f64>, ActuatorError> {
    let terms = body.terms(q0, &Vector6::zeros())?;
    terms
        .jacobian
        .transpose()
        .lu()
        .solve(&terms.gravity)
        .filter(|f| f.iter().all(|v| v.is_finite()))
        .ok_or(ActuatorError::SingularHoldingPose { pose: (*q0).into() })
}

/// The rigid body driven through actuators with lag and through legs with friction, SPEC §9,
/// and, optionally, legs with end stops (SPEC §13).
///
/// The body's q̈ is [`StewartPlatform::acceleration`] of the net leg forces
/// fᵢ − b l̇ᵢ − f_c tanh(l̇ᵢ/v_s) (+ the spring stop force of [`Stroke::leg_force`]),
/// l̇ = J(q) q̇, evaluated in every call of the derivative (so at every RK4 stage), with the
/// body's disturbance wrench at the stage time.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatedPlatform {
    body: StewartPlatform,
    actuator: Actuator,
    friction: LegFriction,
    stroke: Option<Stroke>,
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

fn check_finite(state: &[f64]) -> Result<(), DynamicsError> {
    match state.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DynamicsError::NonFiniteState {
            index,
            value: state[index],
        }),
        None => Ok(()),
    }
}

impl ActuatedPlatform {
    /// The body with an actuator model and leg friction; validates the actuator.
    pub fn new(
        body: StewartPlatform,
        actuator: Actuator,
        friction: LegFriction,
    ) -> Result<Self, ActuatorError> {
        actuator.validate()?;
        Ok(Self {
            body,
            actuator,
            friction,
            stroke: None,
        })
    }

    /// The same plant with stroke limits on its legs: a spring stop adds its force to the
    /// legs' in the dynamics; a failing stop is checked by [`Self::check_end_stops`].
    pub fn with_stroke(mut self, stroke: Stroke) -> Self {
        self.stroke = Some(stroke);
        self
    }

    /// The stroke limits, if any.
    pub fn stroke(&self) -> Option<&Stroke> {
        self.stroke.as_ref()
    }

    /// Writes the six end-stop forces acting at `state`, N (positive extends; zeros without
    /// a spring stop). These are the forces the derivative adds to the legs' (for the log).
    /// Does not allocate.
    pub fn stop_forces(&self, state: &[f64], out: &mut [f64]) -> Result<(), DynamicsError> {
        check_len("state", self.state_dim(), state.len())?;
        check_len("stop force output", 6, out.len())?;
        check_finite(state)?;
        match self.stroke.as_ref().filter(|s| s.is_spring()) {
            None => out.fill(0.0),
            Some(stroke) => {
                let (lengths, rates) = self.leg_lengths_and_rates(state)?;
                for i in 0..6 {
                    out[i] = stroke.leg_force(i, lengths[i], rates[i]);
                }
            }
        }
        Ok(())
    }

    /// With a failing end stop, [`DynamicsError::EndStop`] for the first leg outside its
    /// stroke at `state` (time t); Ok without stroke limits or with a spring stop.
    pub fn check_end_stops(&self, t: f64, state: &[f64]) -> Result<(), DynamicsError> {
        match &self.stroke {
            Some(stroke) if !stroke.is_spring() => {
                check_len("state", self.state_dim(), state.len())?;
                check_finite(state)?;
                let lengths = self
                    .body
                    .geometry()
                    .leg_lengths(&Vector6::from_column_slice(&state[..6]))?;
                stroke.check(t, &lengths)
            }
            _ => Ok(()),
        }
    }

    /// The geometric leg lengths lᵢ and rates l̇ = J₁ [ṗ; ω] at a (finite) state.
    fn leg_lengths_and_rates(
        &self,
        state: &[f64],
    ) -> Result<(Vector6<f64>, Vector6<f64>), DynamicsError> {
        let trig = EulerTrig::new(&Vector3::new(state[3], state[4], state[5]));
        let p = Vector3::new(state[0], state[1], state[2]);
        let legs = self.body.geometry().legs_at(&p, &trig.rotation())?;
        let v = Vector3::new(state[6], state[7], state[8]);
        let omega = trig.omega(&Vector3::new(state[9], state[10], state[11]));
        let rates = Vector6::from_fn(|i, _| legs.units[i].dot(&(v + omega.cross(&legs.arms[i]))));
        Ok((legs.lengths, rates))
    }

    /// The rigid body.
    pub fn body(&self) -> &StewartPlatform {
        &self.body
    }

    /// The actuator model.
    pub fn actuator(&self) -> Actuator {
        self.actuator
    }

    /// The leg friction.
    pub fn friction(&self) -> LegFriction {
        self.friction
    }

    /// The static holding forces at q₀ (see [`holding_forces`]).
    pub fn holding_forces(&self, q0: &Vector6<f64>) -> Result<Vector6<f64>, ActuatorError> {
        holding_forces(&self.body, q0)
    }

    /// Writes the initial state [q₀, q̇₀] or [q₀, q̇₀, f(0)] with f(0) the holding forces at q₀.
    pub fn initial_state(
        &self,
        q0: &Vector6<f64>,
        qd0: &Vector6<f64>,
        out: &mut [f64],
    ) -> Result<(), ActuatorError> {
        check_len("initial state", self.state_dim(), out.len())?;
        out[..6].copy_from_slice(q0.as_slice());
        out[6..STATE_DIM].copy_from_slice(qd0.as_slice());
        if self.actuator.has_state() {
            out[STATE_DIM..].copy_from_slice(self.holding_forces(q0)?.as_slice());
        }
        Ok(())
    }

    /// Writes the actuator forces f acting at `state` for a commanded `input`: the force
    /// states with a first-order actuator, the clamped command with an ideal one.
    pub fn actuator_forces(
        &self,
        state: &[f64],
        input: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        check_len("state", self.state_dim(), state.len())?;
        check_len("input", 6, input.len())?;
        check_len("actuator force output", 6, out.len())?;
        if self.actuator.has_state() {
            out.copy_from_slice(&state[STATE_DIM..]);
        } else {
            self.body.saturate(input, out);
        }
        Ok(())
    }
}

impl Plant for ActuatedPlatform {
    fn state_dim(&self) -> usize {
        if self.actuator.has_state() {
            ACTUATED_STATE_DIM
        } else {
            STATE_DIM
        }
    }

    fn input_dim(&self) -> usize {
        6
    }

    fn output_dim(&self) -> usize {
        6
    }

    /// ẋ = [q̇, q̈(net leg forces), (u − f)/T] with u the clamped command, SPEC §9 (and
    /// the spring stop forces of SPEC §13 in the net leg forces).
    #[inline]
    fn derivative(
        &self,
        t: f64,
        state: &[f64],
        input: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.state_dim();
        check_len("state", n, state.len())?;
        check_len("input", 6, input.len())?;
        check_len("derivative output", n, out.len())?;
        if !t.is_finite() {
            return Err(DynamicsError::NonFiniteTime { t });
        }
        check_finite(state)?;
        if let Some(index) = input.iter().position(|v| !v.is_finite()) {
            return Err(DynamicsError::NonFiniteInput {
                index,
                value: input[index],
            });
        }
        let q = Vector6::from_column_slice(&state[..6]);
        let qd = Vector6::from_column_slice(&state[6..STATE_DIM]);
        let limit = self.body.force_limit();
        let u = Vector6::from_fn(|i, _| input[i].clamp(-limit, limit));
        let mut net = match self.actuator {
            Actuator::Ideal => u,
            Actuator::FirstOrder { time_constant } => {
                let f = Vector6::from_column_slice(&state[STATE_DIM..]);
                for i in 0..6 {
                    out[STATE_DIM + i] = (u[i] - f[i]) / time_constant;
                }
                f
            }
        };
        let friction = !self.friction.is_none();
        let spring = self.stroke.as_ref().filter(|s| s.is_spring());
        if friction || spring.is_some() {
            // l̇ᵢ = ŝᵢ·(ṗ + ω × bᵢ) = (J₁ [ṗ; ω])ᵢ, without building the 6×6 Jacobian.
            let trig = EulerTrig::new(&Vector3::new(q[3], q[4], q[5]));
            let p = Vector3::new(q[0], q[1], q[2]);
            let legs = self.body.geometry().legs_at(&p, &trig.rotation())?;
            let v = Vector3::new(qd[0], qd[1], qd[2]);
            let omega = trig.omega(&Vector3::new(qd[3], qd[4], qd[5]));
            for i in 0..6 {
                let rate = legs.units[i].dot(&(v + omega.cross(&legs.arms[i])));
                if friction {
                    net[i] -= self.friction.force(rate);
                }
                if let Some(stroke) = spring {
                    net[i] += stroke.leg_force(i, legs.lengths[i], rate);
                }
            }
        }
        let wrench = self.body.disturbance().wrench(t);
        let qdd = self.body.acceleration(&q, &qd, &net, &wrench)?;
        if let Some(index) = qdd.iter().position(|v| !v.is_finite()) {
            return Err(DynamicsError::NonFiniteDerivative {
                index: index + 6,
                value: qdd[index],
                t,
            });
        }
        out[..6].copy_from_slice(&state[6..STATE_DIM]);
        out[6..STATE_DIM].copy_from_slice(qdd.as_slice());
        Ok(())
    }

    /// The clamped command uᵢ = clamp(τᵢ, ±force_limit) that the actuators receive.
    fn saturate(&self, input: &[f64], applied: &mut [f64]) {
        self.body.saturate(input, applied);
    }

    /// The six leg lengths lᵢ(q), m.
    fn measure(&self, t: f64, state: &[f64], out: &mut [f64]) -> Result<(), DynamicsError> {
        check_len("state", self.state_dim(), state.len())?;
        check_finite(state)?;
        self.body.measure(t, &state[..STATE_DIM], out)
    }
}
