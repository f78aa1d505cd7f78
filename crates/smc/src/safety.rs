//! A safety supervisor beside the controller (SPEC §13 `[controller.safety]`): a workspace
//! box on the state the controller acts on, and the holding forces of the last safe pose.
//!
//! At each step the supervisor checks the pose q (m, rad) against [min, max] per channel.
//! Inside, q becomes the last safe pose. At the first step outside, the supervisor trips: the
//! command of that step is the static holding forces of the last safe pose on the
//! controller's model (Jᵀ(q_safe) τ = G(q_safe), clamped to the force limit), and the run
//! ends with a [`SafetyStop`].

use crate::CHANNELS;
use nalgebra::Vector6;
use stewart_dynamics::{StewartPlatform, holding_forces};
use thiserror::Error;

/// The unit of channel c: m for x, y, z; rad for φ, θ, ψ.
fn unit(channel: usize) -> &'static str {
    if channel < 3 { "m" } else { "rad" }
}

/// x rounded to 1e-9, so that 2.3100000000000005 s prints as 2.31.
fn rounded(x: f64) -> f64 {
    let r = (x * 1e9).round() / 1e9;
    if r.is_finite() { r } else { x }
}

/// A box of poses, [min, max] per channel (x, y, z in m; φ, θ, ψ in rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    min: Vector6<f64>,
    max: Vector6<f64>,
}

/// An invalid workspace or supervisor.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SafetyError {
    /// A bound is not finite, or min ≥ max.
    #[error(
        "workspace_min[{channel}] and workspace_max[{channel}] ({}) must be finite with min < max, got [{min}, {max}] {}",
        CHANNELS[*channel], unit(*channel)
    )]
    InvalidBounds {
        /// Channel index, 0-based.
        channel: usize,
        /// The lower bound given.
        min: f64,
        /// The upper bound given.
        max: f64,
    },
    /// The pose the run starts from is outside the box.
    #[error(
        "the initial pose has {} = {value} {}, outside [{min}, {max}] {}",
        CHANNELS[*channel], unit(*channel), unit(*channel)
    )]
    InitialPoseOutside {
        /// Channel index, 0-based.
        channel: usize,
        /// The initial pose's value.
        value: f64,
        /// The lower bound.
        min: f64,
        /// The upper bound.
        max: f64,
    },
}

impl SafetyError {
    /// The key below `controller.safety` the error is about (`workspace_min[2]`, ...).
    pub fn key(&self) -> String {
        match self {
            Self::InvalidBounds { channel, min, .. } if !min.is_finite() => {
                format!("workspace_min[{channel}]")
            }
            Self::InvalidBounds { channel, .. } => format!("workspace_max[{channel}]"),
            Self::InitialPoseOutside {
                channel,
                value,
                min,
                ..
            } => {
                if value < min {
                    format!("workspace_min[{channel}]")
                } else {
                    format!("workspace_max[{channel}]")
                }
            }
        }
    }
}

/// `value`, outside [min, max], at six significant digits where those still show it outside
/// (`0.75038`, not `0.7503803247442716`), else in full (`0.7500000001` stays itself).
fn outside(value: f64, min: f64, max: f64) -> String {
    let short = stewart_kinematics::fmt::num(value);
    match short.parse::<f64>() {
        Ok(v) if v < min || v > max => short,
        _ => format!("{value}"),
    }
}

/// Why a supervisor stopped a run: the first channel outside the workspace, and when.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error(
    "safety stop: {} at {} {}, outside [{min}, {max}] {}, t = {} s",
    CHANNELS[*channel], outside(*value, *min, *max), unit(*channel), unit(*channel), rounded(*t)
)]
pub struct SafetyStop {
    /// Channel index, 0-based (x, y, z, φ, θ, ψ).
    pub channel: usize,
    /// The state's value there (m or rad).
    pub value: f64,
    /// The workspace's lower bound.
    pub min: f64,
    /// The workspace's upper bound.
    pub max: f64,
    /// Time of the step, s.
    pub t: f64,
}

impl Workspace {
    /// The box [min, max] (each finite, min < max per channel).
    pub fn new(min: [f64; 6], max: [f64; 6]) -> Result<Self, SafetyError> {
        for channel in 0..6 {
            let (lo, hi) = (min[channel], max[channel]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(SafetyError::InvalidBounds {
                    channel,
                    min: lo,
                    max: hi,
                });
            }
        }
        Ok(Self {
            min: Vector6::from(min),
            max: Vector6::from(max),
        })
    }

    /// Lower bounds.
    pub fn min(&self) -> &Vector6<f64> {
        &self.min
    }

    /// Upper bounds.
    pub fn max(&self) -> &Vector6<f64> {
        &self.max
    }

    /// The first channel of q outside the box (a NaN is outside), as the stop at time t.
    #[inline]
    pub fn check(&self, t: f64, q: &Vector6<f64>) -> Result<(), SafetyStop> {
        match (0..6).find(|&c| !(self.min[c] <= q[c] && q[c] <= self.max[c])) {
            None => Ok(()),
            Some(channel) => Err(SafetyStop {
                channel,
                value: q[channel],
                min: self.min[channel],
                max: self.max[channel],
                t,
            }),
        }
    }
}

/// The workspace supervisor of one run: the box, the model that holds the platform, the last
/// safe pose and, once tripped, the stop and the holding forces.
#[derive(Debug, Clone)]
pub struct SafetySupervisor {
    workspace: Workspace,
    model: StewartPlatform,
    last_safe: Vector6<f64>,
    tripped: Option<(SafetyStop, Option<Vector6<f64>>)>,
}

impl SafetySupervisor {
    /// A supervisor of `workspace` holding with `model`, for a run that starts at
    /// `initial_pose` (which must be inside; it is the last safe pose until a step is).
    pub fn new(
        workspace: Workspace,
        model: StewartPlatform,
        initial_pose: Vector6<f64>,
    ) -> Result<Self, SafetyError> {
        if let Err(stop) = workspace.check(0.0, &initial_pose) {
            return Err(SafetyError::InitialPoseOutside {
                channel: stop.channel,
                value: stop.value,
                min: stop.min,
                max: stop.max,
            });
        }
        Ok(Self {
            workspace,
            model,
            last_safe: initial_pose,
            tripped: None,
        })
    }

    /// The workspace.
    pub fn workspace(&self) -> &Workspace {
        &self.workspace
    }

    /// The force limit of the model, N (the holding forces are clamped to it).
    pub fn force_limit(&self) -> f64 {
        self.model.force_limit()
    }

    /// The last pose found inside the workspace.
    pub fn last_safe(&self) -> &Vector6<f64> {
        &self.last_safe
    }

    /// The stop, once the supervisor tripped.
    pub fn tripped(&self) -> Option<&SafetyStop> {
        self.tripped.as_ref().map(|(s, _)| s)
    }

    /// The holding forces of the trip (τ before clamping), once tripped (if computable).
    pub fn holding(&self) -> Option<&Vector6<f64>> {
        self.tripped.as_ref().and_then(|(_, h)| h.as_ref())
    }

    /// Checks the state the controller acts on at time t. Inside: [`Check::Safe`], and q is
    /// the last safe pose. At the first step outside: [`Check::Tripped`] with the holding
    /// forces of the last safe pose on the model (Jᵀτ = G, not clamped; `None` at a singular
    /// pose, where the caller holds its last command), and the supervisor stays tripped.
    /// Once tripped: the stop, as an error. Does not allocate.
    #[inline]
    pub fn check(&mut self, t: f64, q: &Vector6<f64>) -> Result<Check, SafetyStop> {
        if let Some((stop, _)) = &self.tripped {
            return Err(*stop);
        }
        match self.workspace.check(t, q) {
            Ok(()) => {
                self.last_safe = *q;
                Ok(Check::Safe)
            }
            Err(stop) => {
                let hold = holding_forces(&self.model, &self.last_safe).ok();
                self.tripped = Some((stop, hold));
                Ok(Check::Tripped(hold))
            }
        }
    }
}

/// What a supervisor's check found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    /// The state is inside the workspace.
    Safe,
    /// The state left the workspace at this step: the holding forces of the last safe pose
    /// (`None` where they cannot be computed).
    Tripped(Option<Vector6<f64>>),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn workspace() -> Workspace {
        Workspace::new(
            [-0.1, -0.1, 0.15, -0.3, -0.3, -0.5],
            [0.1, 0.1, 0.35, 0.3, 0.3, 0.5],
        )
        .unwrap()
    }

    #[test]
    fn the_first_channel_outside_is_named_with_its_bounds_and_time() {
        let w = workspace();
        let q = Vector6::new(0.0, 0.0, 0.3500012, 0.0, 0.4, 0.0);
        let stop = w.check(2.3100000000000005, &q).unwrap_err();
        assert_eq!(
            stop.to_string(),
            "safety stop: z at 0.350001 m, outside [0.15, 0.35] m, t = 2.31 s"
        );
        // Six digits where they show the crossing, every digit where they would hide it.
        let q = Vector6::new(0.0, 0.0, 0.25, 0.7503803247442716, 0.0, 0.0);
        assert!(
            w.check(3.628, &q)
                .unwrap_err()
                .to_string()
                .starts_with("safety stop: phi at 0.75038 rad")
        );
        let q = Vector6::new(0.0, 0.0, 0.3500000001, 0.0, 0.0, 0.0);
        assert!(
            w.check(1.0, &q)
                .unwrap_err()
                .to_string()
                .starts_with("safety stop: z at 0.3500000001 m")
        );
        let q = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, -0.6);
        assert_eq!(
            w.check(1.0, &q).unwrap_err().to_string(),
            "safety stop: psi at -0.6 rad, outside [-0.5, 0.5] rad, t = 1 s"
        );
        // Below the lower bound alike.
        for (psi, shown) in [
            (-0.5003803247442716, "-0.50038"),
            (-0.5000000001, "-0.5000000001"),
        ] {
            let q = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, psi);
            let text = w.check(1.0, &q).unwrap_err().to_string();
            assert!(
                text.starts_with(&format!("safety stop: psi at {shown} rad,")),
                "{text}"
            );
        }
        let nan = Vector6::new(f64::NAN, 0.0, 0.25, 0.0, 0.0, 0.0);
        assert_eq!(w.check(0.0, &nan).unwrap_err().channel, 0);
        assert!(
            w.check(0.0, &Vector6::new(0.1, -0.1, 0.25, 0.0, 0.0, 0.0))
                .is_ok()
        );
    }

    #[test]
    fn bad_bounds_and_an_initial_pose_outside_name_their_key() {
        let e = Workspace::new([0.0; 6], [1.0, 1.0, 0.0, 1.0, 1.0, 1.0]).unwrap_err();
        assert_eq!(e.key(), "workspace_max[2]");
        assert!(e.to_string().contains("(z)"), "{e}");
        let e = Workspace::new([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], [1.0; 6]).unwrap_err();
        assert_eq!(e.key(), "workspace_min[0]");
        let e = SafetySupervisor::new(
            workspace(),
            StewartPlatform::paper(),
            Vector6::new(0.0, 0.0, 0.1, 0.0, 0.0, 0.0),
        )
        .unwrap_err();
        assert_eq!(e.key(), "workspace_min[2]");
        assert_eq!(
            e.to_string(),
            "the initial pose has z = 0.1 m, outside [0.15, 0.35] m"
        );
    }

    #[test]
    fn a_trip_holds_the_last_safe_pose_then_stops() {
        let q0 = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
        let model = StewartPlatform::paper();
        let mut s = SafetySupervisor::new(workspace(), model.clone(), q0).unwrap();
        let safe = Vector6::new(0.01, 0.0, 0.3, 0.0, 0.05, 0.0);
        assert_eq!(s.check(0.1, &safe), Ok(Check::Safe));
        let out = Vector6::new(0.01, 0.0, 0.36, 0.0, 0.05, 0.0);
        let Ok(Check::Tripped(Some(hold))) = s.check(0.2, &out) else {
            panic!("the supervisor trips with holding forces");
        };
        assert_eq!(hold, holding_forces(&model, &safe).unwrap());
        // Jᵀτ = G at the safe pose.
        let terms = model.terms(&safe, &Vector6::zeros()).unwrap();
        assert!((terms.jacobian.transpose() * hold - terms.gravity).amax() < 1e-12);
        let stop = *s.tripped().unwrap();
        assert_eq!(stop.channel, 2);
        assert_eq!(s.check(0.3, &safe), Err(stop));
    }
}
