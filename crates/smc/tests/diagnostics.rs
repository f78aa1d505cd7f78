//! The command's diagnostic groups, the trait's default diagnostics and the units of the
//! workspace supervisor's messages (survivors of `cargo mutants`, see MUTANTS.md).

use nalgebra::Vector6;
use stewart_smc::{ControlCommand, Controller, PlatformState, Reference, SmcError, Workspace};

/// Every group reads back what was written to it, and only it.
#[test]
fn diagnostic_groups_read_back_their_own_values() {
    let mut cmd = ControlCommand::default();
    for g in 0..3 {
        let v = Vector6::from_fn(|i, _| (10 * g + i) as f64 + 0.5);
        cmd.set_group(g, &v);
    }
    for g in 0..3 {
        let v = Vector6::from_fn(|i, _| (10 * g + i) as f64 + 0.5);
        assert_eq!(cmd.group(g), v, "group {g}");
        assert_eq!(&cmd.diagnostics[6 * g..6 * g + 6], v.as_slice());
    }
}

/// A controller that does not declare diagnostics has none (the trait's default): no empty
/// column names reach the log.
#[test]
fn a_controller_without_diagnostics_declares_none() {
    struct Hold;
    impl Controller for Hold {
        fn step(
            &mut self,
            _t: f64,
            _state: &PlatformState,
            _reference: &Reference,
            out: &mut ControlCommand,
        ) -> Result<(), SmcError> {
            out.tau = Vector6::zeros();
            Ok(())
        }
    }
    let mut c = Hold;
    c.reset();
    assert_eq!(c.diagnostics(), Vec::<String>::new());
}

/// Channels 0–2 are in m, 3–5 in rad, at the boundary between them too.
#[test]
fn stop_messages_give_each_channel_its_unit() {
    let w = Workspace::new([-1.0; 6], [1.0; 6]).unwrap();
    for (c, unit) in [(2, "m"), (3, "rad")] {
        let mut q = Vector6::zeros();
        q[c] = 2.0;
        let text = w.check(0.0, &q).unwrap_err().to_string();
        assert!(
            text.contains(&format!("at 2 {unit}, outside [-1, 1] {unit}")),
            "{text}"
        );
    }
}

/// The supervisor reports its model's force limit, and after a trip the holding forces it
/// returned (Jᵀτ = G at the last safe pose).
#[test]
fn the_supervisor_reports_its_limit_and_holding_forces() {
    use stewart_dynamics::{DisturbanceSchedule, RigidBodyParams, StewartPlatform};
    use stewart_smc::{Check, SafetySupervisor};
    let model = StewartPlatform::new(
        stewart_kinematics::Geometry::paper(),
        RigidBodyParams::paper(),
        37.5,
        DisturbanceSchedule::none(),
    )
    .unwrap();
    let w = Workspace::new(
        [-0.1, -0.1, 0.15, -0.3, -0.3, -0.5],
        [0.1, 0.1, 0.35, 0.3, 0.3, 0.5],
    )
    .unwrap();
    let q0 = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
    let mut s = SafetySupervisor::new(w, model.clone(), q0).unwrap();
    assert_eq!(s.force_limit(), 37.5);
    assert_eq!(s.holding(), None);
    let out = Vector6::new(0.0, 0.0, 0.4, 0.0, 0.0, 0.0);
    let Ok(Check::Tripped(Some(hold))) = s.check(0.1, &out) else {
        panic!("the supervisor trips with holding forces");
    };
    assert_eq!(s.holding(), Some(&hold));
    let terms = model.terms(&q0, &Vector6::zeros()).unwrap();
    assert!((terms.jacobian.transpose() * hold - terms.gravity).amax() < 1e-12);
}
