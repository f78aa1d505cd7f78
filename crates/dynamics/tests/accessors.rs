//! Small contracts that the physics tests do not reach (survivors of `cargo mutants`, see
//! MUTANTS.md): a square wave's phase counts from its start, the friction's velocity scale and
//! the actuated plant's dimensions are what was built.

use stewart_dynamics::{
    ActuatedPlatform, Actuator, DisturbanceSpec, EndStop, LegFriction, Plant, StewartPlatform,
    Stroke, WrenchComponent,
};

/// A square wave starting at 0.25 s with period 0.2 s: +A on [0.25, 0.35), −A on [0.35, 0.45),
/// whatever the start's phase in the period; 0 outside [start, end).
#[test]
fn a_square_wave_counts_its_phase_from_its_start() {
    let w = DisturbanceSpec::square(WrenchComponent::Fx, 0.25, 1.0, 2.0, 0.2);
    for (t, v) in [
        (0.2, 0.0),
        (0.26, 2.0),
        (0.3, 2.0),
        (0.36, -2.0),
        (0.44, -2.0),
        (0.5, 2.0),
        (0.99, -2.0),
        (1.0, 0.0),
    ] {
        assert_eq!(w.value(t), v, "t = {t}");
    }
}

#[test]
fn friction_and_actuated_plant_report_what_they_were_built_with() {
    let friction = LegFriction::new(2.0, 0.3, 2e-3).unwrap();
    assert_eq!(
        (
            friction.viscous(),
            friction.coulomb(),
            friction.velocity_scale()
        ),
        (2.0, 0.3, 2e-3)
    );
    let plant = ActuatedPlatform::new(StewartPlatform::paper(), Actuator::Ideal, friction).unwrap();
    assert_eq!((plant.input_dim(), plant.output_dim()), (6, 6));
}

/// A stroke reports the window, stop and offsets it was built with.
#[test]
fn a_stroke_reports_what_it_was_built_with() {
    let stop = EndStop::Spring {
        stiffness: 2e5,
        damping: 300.0,
    };
    let offsets = [1e-3, -2e-3, 0.0, 5e-4, 0.0, -1e-4];
    let s = Stroke::new(0.17, 0.43, stop)
        .unwrap()
        .with_leg_offsets(offsets)
        .unwrap();
    assert_eq!((s.window().min, s.window().max), (0.17, 0.43));
    assert_eq!(s.stop(), stop);
    assert_eq!(s.leg_offsets(), offsets);
}
