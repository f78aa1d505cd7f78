//! The sliding mode controller with model-based equivalent control (SPEC §3, paper Eqs. 19–21).

use crate::{
    ControlCommand, Controller, GainScheduler, PlatformState, ReachingLaw, Reference, SmcError,
};
use nalgebra::{Matrix6, Vector6};
use stewart_dynamics::{DisturbanceSchedule, Payload, RigidBodyParams, StewartPlatform};

/// The controller's model of the plant: M̂, Ĉ, Ĝ and Ĵ.
#[derive(Clone, Debug)]
pub struct NominalModel {
    platform: StewartPlatform,
    pivot_threshold: f64,
}

impl NominalModel {
    /// Uses the given platform model as it is (its disturbances are ignored).
    pub fn new(platform: StewartPlatform) -> Self {
        Self {
            platform,
            pivot_threshold: Self::DEFAULT_PIVOT_THRESHOLD,
        }
    }

    /// Default smallest/largest LU pivot ratio of Ĵᵀ accepted before reporting a singularity.
    pub const DEFAULT_PIVOT_THRESHOLD: f64 = 1e-9;

    /// The plant's own parameters with the mass and the inertia scaled, for robustness runs.
    pub fn perturbed(
        plant: &StewartPlatform,
        mass_scale: f64,
        inertia_scale: f64,
    ) -> Result<Self, SmcError> {
        for (name, s) in [("mass_scale", mass_scale), ("inertia_scale", inertia_scale)] {
            if !(s.is_finite() && s > 0.0) {
                return Err(SmcError::InvalidParameter {
                    name,
                    reason: format!("{s} must be finite and > 0"),
                });
            }
        }
        let p = plant.params();
        let params = RigidBodyParams {
            mass: p.mass * mass_scale,
            inertia: p.inertia * inertia_scale,
            gravity: p.gravity,
        };
        let platform = StewartPlatform::new(
            plant.geometry().clone(),
            params,
            plant.force_limit(),
            DisturbanceSchedule::default(),
        )?;
        // A payload (centre-of-mass offset, full inertia) stays in the model, its inertia scaled.
        let platform = match plant.payload() {
            Some(p) => platform.with_payload(Payload {
                com_offset: p.com_offset,
                inertia: p.inertia * inertia_scale,
            })?,
            None => platform,
        };
        Ok(Self::new(platform))
    }

    /// The underlying rigid-body model.
    pub fn platform(&self) -> &StewartPlatform {
        &self.platform
    }

    /// The leg forces that give the acceleration `qdd` in state `state` on this model:
    /// τ = Ĵ⁻ᵀ(M̂ q̈ + Ĉ q̇ + Ĝ), the equivalent-control step of every model-based controller
    /// (paper Eq. 20).
    #[inline]
    pub fn leg_forces(
        &self,
        state: &PlatformState,
        qdd: &Vector6<f64>,
    ) -> Result<Vector6<f64>, SmcError> {
        self.leg_forces_at(&state.q, &state.qd, qdd)
    }

    /// [`Self::leg_forces`] with the model evaluated at (q, q̇) given separately (e.g. a
    /// predicted state).
    pub fn leg_forces_at(
        &self,
        q: &Vector6<f64>,
        qd: &Vector6<f64>,
        qdd: &Vector6<f64>,
    ) -> Result<Vector6<f64>, SmcError> {
        let terms = self.platform.terms(q, qd)?;
        let q_force = terms.mass * qdd + terms.coriolis + terms.gravity;
        solve_leg_forces(&terms.jacobian, &q_force, self.pivot_threshold)
    }

    /// Smallest/largest LU pivot ratio of Ĵᵀ accepted before reporting a singular Jacobian.
    pub fn pivot_threshold(&self) -> f64 {
        self.pivot_threshold
    }
}

/// Sliding mode control: σ = α∘e + ė, Q = M̂(q̈_ref + α∘ė + r(σ)) + Ĉq̇ + Ĝ, τ = clamp(Ĵ⁻ᵀQ).
///
/// On the nominal, unsaturated model this gives σ̇ = −r(σ) (paper Eqs. 19–21).
pub struct SlidingMode {
    model: NominalModel,
    law: ReachingLaw,
    scheduler: Box<dyn GainScheduler>,
    force_limit: f64,
    hold_period: Option<f64>,
}

impl std::fmt::Debug for SlidingMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SlidingMode")
            .field("law", &self.law)
            .field("force_limit", &self.force_limit)
            .finish_non_exhaustive()
    }
}

impl SlidingMode {
    /// Default smallest/largest LU pivot ratio of Ĵᵀ accepted before reporting a singularity.
    pub const DEFAULT_PIVOT_THRESHOLD: f64 = NominalModel::DEFAULT_PIVOT_THRESHOLD;

    /// Diagnostic group of σ.
    pub const SIGMA: usize = 0;
    /// Diagnostic group of α.
    pub const ALPHA: usize = 1;
    /// Diagnostic group of Γ.
    pub const GAMMA: usize = 2;

    /// Builds the controller; `force_limit` > 0 is the clamp on each leg force, N.
    pub fn new(
        model: NominalModel,
        law: ReachingLaw,
        scheduler: Box<dyn GainScheduler>,
        force_limit: f64,
    ) -> Result<Self, SmcError> {
        if !(force_limit.is_finite() && force_limit > 0.0) {
            return Err(SmcError::InvalidParameter {
                name: "force_limit",
                reason: format!("{force_limit} must be finite and > 0"),
            });
        }
        if let ReachingLaw::Saturation { boundary } = law
            && !(boundary.is_finite() && boundary > 0.0)
        {
            return Err(SmcError::InvalidParameter {
                name: "reaching_law.boundary",
                reason: format!("{boundary} must be finite and > 0"),
            });
        }
        Ok(Self {
            model,
            law,
            scheduler,
            force_limit,
            hold_period: None,
        })
    }

    /// Compensates the zero-order hold of period `h`: the model terms are evaluated at the
    /// state predicted for the middle of the hold interval, q + q̇h/2 + a h²/8 and q̇ + a h/2
    /// with a the commanded acceleration, instead of at the sampled state.
    ///
    /// The plain law's σ̇ = −r(σ) holds only at the sampling instants; over a hold interval
    /// the pose moves and Ĵᵀ(q)τ drifts, which leaves a tracking error ∝ h. The prediction
    /// makes that error O(h²).
    pub fn with_hold_compensation(mut self, h: f64) -> Result<Self, SmcError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(SmcError::InvalidParameter {
                name: "hold_compensation",
                reason: format!("hold period {h} must be finite and > 0"),
            });
        }
        self.hold_period = Some(h);
        Ok(self)
    }

    /// The reaching law in use.
    pub fn reaching_law(&self) -> ReachingLaw {
        self.law
    }

    /// The nominal model in use.
    pub fn model(&self) -> &NominalModel {
        &self.model
    }

    /// σ = α∘e + ė and τ_cmd = Ĵ⁻ᵀQ, Q = M̂(q̈_ref + α∘ė + r(σ)) + Ĉq̇ + Ĝ (paper Eq. 20).
    fn equivalent_control(
        &self,
        state: &PlatformState,
        reference: &Reference,
        alpha: &Vector6<f64>,
        gamma: &Vector6<f64>,
    ) -> Result<(Vector6<f64>, Vector6<f64>), SmcError> {
        let (e, ed) = crate::tracking_error(state, reference);
        let sigma = alpha.component_mul(&e) + ed;
        let r = self.law.apply(gamma, &sigma);
        let qdd = reference.qdd + alpha.component_mul(&ed) + r;
        let tau_cmd = match self.hold_period {
            None => self.model.leg_forces(state, &qdd)?,
            Some(h) => {
                let q_mid = state.q + state.qd * (0.5 * h) + qdd * (0.125 * h * h);
                let qd_mid = state.qd + qdd * (0.5 * h);
                self.model.leg_forces_at(&q_mid, &qd_mid, &qdd)?
            }
        };
        Ok((sigma, tau_cmd))
    }
}

/// Solves Ĵᵀ τ = Q for the leg forces by LU with partial pivoting (τ = Ĵ⁻ᵀQ, paper Eq. 20).
///
/// A smallest/largest pivot ratio below `pivot_threshold` is reported as a singular Jacobian.
pub fn solve_leg_forces(
    jacobian: &Matrix6<f64>,
    q_force: &Vector6<f64>,
    pivot_threshold: f64,
) -> Result<Vector6<f64>, SmcError> {
    let lu = jacobian.transpose().lu();
    let u = lu.u();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for i in 0..6 {
        let p = u[(i, i)].abs();
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let ratio = if hi > 0.0 { lo / hi } else { 0.0 };
    let singular = SmcError::SingularJacobian {
        pivot_ratio: ratio,
        threshold: pivot_threshold,
    };
    if ratio.is_nan() || ratio < pivot_threshold {
        return Err(singular);
    }
    lu.solve(q_force).ok_or(singular)
}

/// True when every entry is finite.
#[inline]
pub(crate) fn all_finite(v: &Vector6<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Refuses a non-finite state or reference before a controller uses them.
#[inline]
pub(crate) fn check_inputs(state: &PlatformState, reference: &Reference) -> Result<(), SmcError> {
    if !(all_finite(&state.q) && all_finite(&state.qd)) {
        return Err(SmcError::NonFinite { what: "state" });
    }
    if !(all_finite(&reference.q) && all_finite(&reference.qd) && all_finite(&reference.qdd)) {
        return Err(SmcError::NonFinite { what: "reference" });
    }
    Ok(())
}

/// Refuses a non-finite command, then clamps it to ±`limit` into `out.tau`.
#[inline]
pub fn clamp_command(
    tau_cmd: Vector6<f64>,
    limit: f64,
    out: &mut ControlCommand,
) -> Result<(), SmcError> {
    if !all_finite(&tau_cmd) {
        return Err(SmcError::NonFinite { what: "command" });
    }
    out.tau_cmd = tau_cmd;
    out.tau = tau_cmd.map(|f| f.clamp(-limit, limit));
    Ok(())
}

impl Controller for SlidingMode {
    fn step(
        &mut self,
        _t: f64,
        state: &PlatformState,
        reference: &Reference,
        out: &mut ControlCommand,
    ) -> Result<(), SmcError> {
        check_inputs(state, reference)?;
        let (e, ed) = crate::tracking_error(state, reference);
        let (mut alpha, mut gamma) = (Vector6::zeros(), Vector6::zeros());
        self.scheduler.gains(&e, &ed, &mut alpha, &mut gamma)?;
        let (sigma, tau_cmd) = self.equivalent_control(state, reference, &alpha, &gamma)?;
        out.set_group(Self::SIGMA, &sigma);
        out.set_group(Self::ALPHA, &alpha);
        out.set_group(Self::GAMMA, &gamma);
        clamp_command(tau_cmd, self.force_limit, out)
    }

    fn diagnostics(&self) -> Vec<String> {
        ["sigma", "alpha", "gamma"]
            .iter()
            .flat_map(|p| crate::channel_columns(p))
            .collect()
    }
}
