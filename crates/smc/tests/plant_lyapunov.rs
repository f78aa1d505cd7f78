//! Lyapunov decrease on trajectories of the plant (SPEC §3, paper Eqs. 19–21).
//!
//! The closed loop is integrated with the dynamics crate's rigid-body plant (`Plant::derivative`,
//! the Newton–Euler path, RK4 over each held command), not with the controller's model. The
//! test recomputes everything from the logged q, q̇, τ and the reference: e = q_ref − q,
//! ė = q̇_ref − q̇, α and Γ (fixed, or the fuzzy systems evaluated here on the normalised
//! inputs), σ = α∘e + ė, and σ̇ = α̇∘e + α∘ė + q̈_ref − q̈ with q̈ the plant's acceleration under
//! the logged τ.
//!
//! What the law promises at every sampling instant (nominal model, unsaturated):
//! σ̇ = −r(σ) + α̇∘e, so with V = ½σᵀσ
//! - linear, fixed gains: V̇ = −σᵀΓσ ≤ −2 min(Γ) V;
//! - sign: V̇ = −Σ Γᵢ|σᵢ|;
//! - saturation: V̇ = −Σ Γᵢ σᵢ sat(σᵢ/φ);
//! - fuzzy α: V̇ = −σᵀr(σ) + σᵀ(α̇∘e). The proof needs |α̇ᵢ eᵢ| < rᵢ(σ) sign(σᵢ) in every
//!   channel with σᵢ ≠ 0 (the α̇ term dominated by the reaching term); where it holds, V̇ < 0.
//!
//! With model mismatch (nominal mass × s_m, inertia × s_I, no payload so M = blockdiag(mI₃,
//! EᵀI_AE) and M⁻¹M̂ = diag(s_m, s_m, s_m, s_I, s_I, s_I)) and a force disturbance f_d:
//! σ̇ = −s∘r(σ) + d, d = (1 − s)∘(a₀ + M⁻¹(Cq̇ + G)) − M⁻¹[f_d; 0], a₀ = q̈_ref + α∘ė.
//! For the sign law σᵢσ̇ᵢ = |σᵢ|(−sᵢΓᵢ + sign(σᵢ) dᵢ): with the bound
//! Bᵢ = |1 − sᵢ|(|a₀ᵢ| + |(M⁻¹(Cq̇ + G))ᵢ|) + f̄ᵢ/m ≥ |dᵢ| (f̄ the disturbance amplitude), the
//! reaching condition σᵢσ̇ᵢ ≤ −(sᵢΓᵢ − Bᵢ)|σᵢ| < 0 holds wherever sᵢΓᵢ > Bᵢ, and fails
//! wherever sign(σᵢ) dᵢ > sᵢΓᵢ.

use nalgebra::Vector6;
use proptest::prelude::*;
use stewart_dynamics::{
    DisturbanceSchedule, DisturbanceSpec, Plant, RigidBodyParams, Rk4, StewartPlatform,
    WrenchComponent,
};
use stewart_fuzzy::{Fis, paper};
use stewart_kinematics::{Geometry, strategies};
use stewart_smc::{
    ControlCommand, Controller, FixedGains, FuzzyGains, FuzzyScaling, NominalModel, PlatformState,
    ReachingLaw, Reference, SlidingMode,
};

const DT: f64 = 1e-3;

fn plant(disturbance: DisturbanceSchedule) -> StewartPlatform {
    StewartPlatform::new(
        Geometry::paper(),
        RigidBodyParams::paper(),
        f64::INFINITY,
        disturbance,
    )
    .unwrap()
}

/// A smooth reference: q_ref(t) = c + a∘sin(ωt + φ), with its two derivatives.
#[derive(Clone, Copy, Debug)]
struct Sine {
    centre: Vector6<f64>,
    amp: Vector6<f64>,
    omega: Vector6<f64>,
    phase: Vector6<f64>,
}

impl Sine {
    fn at(&self, t: f64) -> Reference {
        let arg = (self.omega * t) + self.phase;
        Reference {
            q: self.centre + self.amp.component_mul(&arg.map(f64::sin)),
            qd: self
                .amp
                .component_mul(&self.omega)
                .component_mul(&arg.map(f64::cos)),
            qdd: -self
                .amp
                .component_mul(&self.omega.component_mul(&self.omega))
                .component_mul(&arg.map(f64::sin)),
        }
    }
}

/// The gains as the test computes them, independently of the scheduler's code.
enum Gains {
    Fixed(Vector6<f64>, Vector6<f64>),
    /// Optional α and Γ systems over the fixed ones, SPEC §3 normalisation.
    Fuzzy {
        fixed: (Vector6<f64>, Vector6<f64>),
        alpha: Option<Box<Fis>>,
        gamma: Option<Box<Fis>>,
    },
}

impl Gains {
    fn eval(&self, e: &Vector6<f64>, ed: &Vector6<f64>) -> (Vector6<f64>, Vector6<f64>) {
        match self {
            Gains::Fixed(a, g) => (*a, *g),
            Gains::Fuzzy {
                fixed,
                alpha,
                gamma,
            } => {
                let (mut a, mut g) = *fixed;
                for i in 0..6 {
                    let x = [
                        (e[i] / stewart_smc::E_SCALE[i]).clamp(-1.0, 1.0),
                        (ed[i] / stewart_smc::EDOT_SCALE[i]).clamp(-1.0, 1.0),
                    ];
                    if let Some(f) = alpha {
                        a[i] = f.evaluate(&x).unwrap()[0];
                    }
                    if let Some(f) = gamma {
                        g[i] = f.evaluate(&x).unwrap()[0];
                    }
                }
                (a, g)
            }
        }
    }

    fn scheduler(&self) -> Box<dyn stewart_smc::GainScheduler> {
        match self {
            Gains::Fixed(a, g) => Box::new(FixedGains::new(*a, *g).unwrap()),
            Gains::Fuzzy {
                fixed,
                alpha,
                gamma,
            } => Box::new(
                FuzzyGains::new(
                    FixedGains::new(fixed.0, fixed.1).unwrap(),
                    alpha.as_deref().cloned(),
                    gamma.as_deref().cloned(),
                    FuzzyScaling::default(),
                )
                .unwrap(),
            ),
        }
    }
}

/// One logged sample: time, state, reference, the held command and the plant's q̈ under it.
struct Sample {
    t: f64,
    q: Vector6<f64>,
    qd: Vector6<f64>,
    r: Reference,
    qdd: Vector6<f64>,
}

/// Runs the closed loop for `steps` periods of `DT` on `plant` (RK4, the command held).
fn run(
    plant: &StewartPlatform,
    model: NominalModel,
    law: ReachingLaw,
    gains: &Gains,
    reference: &Sine,
    x0: (Vector6<f64>, Vector6<f64>),
    steps: usize,
) -> Vec<Sample> {
    let mut smc = SlidingMode::new(model, law, gains.scheduler(), 1e12).unwrap();
    let mut rk4 = Rk4::new(12, 1).unwrap();
    let mut x = [0.0; 12];
    x[..6].copy_from_slice(x0.0.as_slice());
    x[6..].copy_from_slice(x0.1.as_slice());
    let mut cmd = ControlCommand::default();
    let mut log = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * DT;
        let q = Vector6::from_column_slice(&x[..6]);
        let qd = Vector6::from_column_slice(&x[6..]);
        let r = reference.at(t);
        smc.step(t, &PlatformState { q, qd }, &r, &mut cmd).unwrap();
        let mut dx = [0.0; 12];
        plant
            .derivative(t, &x, cmd.tau.as_slice(), &mut dx)
            .unwrap();
        log.push(Sample {
            t,
            q,
            qd,
            r,
            qdd: Vector6::from_column_slice(&dx[6..]),
        });
        rk4.step(plant, t, DT, &mut x, cmd.tau.as_slice()).unwrap();
    }
    log
}

/// What the test derives at one sample: e, σ, σ̇, α̇, Γ and r(σ).
struct Derived {
    e: Vector6<f64>,
    sigma: Vector6<f64>,
    sigma_dot: Vector6<f64>,
    alpha_dot: Vector6<f64>,
    alpha: Vector6<f64>,
    r: Vector6<f64>,
}

fn derive(s: &Sample, gains: &Gains, law: ReachingLaw) -> Derived {
    let e = s.r.q - s.q;
    let ed = s.r.qd - s.qd;
    let edd = s.r.qdd - s.qdd;
    let (alpha, gamma) = gains.eval(&e, &ed);
    // α̇ = dα/dt along (ė, ë), by central differences of the test's own α(e, ė).
    let h = 1e-7;
    let (ap, _) = gains.eval(&(e + ed * h), &(ed + edd * h));
    let (am, _) = gains.eval(&(e - ed * h), &(ed - edd * h));
    let alpha_dot = (ap - am) / (2.0 * h);
    let sigma = alpha.component_mul(&e) + ed;
    let sigma_dot = alpha_dot.component_mul(&e) + alpha.component_mul(&ed) + edd;
    let r = match law {
        ReachingLaw::Linear => gamma.component_mul(&sigma),
        ReachingLaw::Sign => Vector6::from_fn(|i, _| {
            gamma[i]
                * if sigma[i] > 0.0 {
                    1.0
                } else if sigma[i] < 0.0 {
                    -1.0
                } else {
                    0.0
                }
        }),
        ReachingLaw::Saturation { boundary } => {
            Vector6::from_fn(|i, _| gamma[i] * (sigma[i] / boundary).clamp(-1.0, 1.0))
        }
    };
    Derived {
        e,
        sigma,
        sigma_dot,
        alpha_dot,
        alpha,
        r,
    }
}

fn reference() -> impl Strategy<Value = Sine> {
    (
        strategies::reachable_pose(),
        proptest::array::uniform6(0.0..=1.0f64),
        proptest::array::uniform6(0.5..=3.0f64),
        proptest::array::uniform6(0.0..=6.3f64),
    )
        .prop_map(|(centre, a, w, p)| Sine {
            centre,
            // up to 10 mm and 0.05 rad about a reachable pose
            amp: Vector6::from_fn(|i, _| a[i] * if i < 3 { 0.01 } else { 0.05 }),
            omega: Vector6::from(w),
            phase: Vector6::from(p),
        })
}

/// An initial state near the reference's start: up to 10 mm, 0.05 rad, 0.05 m/s, 0.2 rad/s off.
fn start(reference: &Sine, off: [f64; 12]) -> (Vector6<f64>, Vector6<f64>) {
    let r0 = reference.at(0.0);
    let q = r0.q + Vector6::from_fn(|i, _| off[i] * if i < 3 { 0.01 } else { 0.05 });
    let qd = r0.qd + Vector6::from_fn(|i, _| off[6 + i] * if i < 3 { 0.05 } else { 0.2 });
    (q, qd)
}

fn offsets() -> impl Strategy<Value = [f64; 12]> {
    proptest::array::uniform12(-1.0..=1.0f64)
}

fn law() -> impl Strategy<Value = ReachingLaw> {
    prop_oneof![
        Just(ReachingLaw::Linear),
        Just(ReachingLaw::Sign),
        (0.01..=0.2f64).prop_map(|boundary| ReachingLaw::Saturation { boundary }),
    ]
}

fn fixed_gains() -> impl Strategy<Value = (Vector6<f64>, Vector6<f64>)> {
    (
        proptest::array::uniform6(1.0..=9.0f64),
        proptest::array::uniform6(10.0..=90.0f64),
    )
        .prop_map(|(a, g)| (Vector6::from(a), Vector6::from(g)))
}

fn paper_fuzzy(alpha: bool, gamma: bool) -> Gains {
    Gains::Fuzzy {
        fixed: (Vector6::repeat(5.0), Vector6::repeat(50.0)),
        alpha: alpha.then(|| {
            Box::new(paper::alpha_system(paper::ALPHA_RANGE, &paper::ALPHA_TABLE).unwrap())
        }),
        gamma: gamma.then(|| {
            Box::new(paper::gamma_system(paper::GAMMA_RANGE, &paper::GAMMA_TABLE).unwrap())
        }),
    }
}

/// −σᵀr(σ): the V̇ the law promises without α̇.
fn promised_vdot(d: &Derived) -> f64 {
    -d.sigma.dot(&d.r)
}

fn check_reaching_law(d: &Derived, k: usize) -> Result<(), TestCaseError> {
    // σ̇ = −r(σ) + α̇∘e, channel by channel, to 1e-9 of the terms' size.
    let expected = -d.r + d.alpha_dot.component_mul(&d.e);
    let scale = 1.0 + d.r.amax() + d.sigma_dot.amax() + d.alpha.amax() * d.e.amax() * 10.0;
    let err = (d.sigma_dot - expected).amax();
    prop_assert!(
        err <= 1e-9 * scale,
        "sample {k}: |σ̇ − (−r + α̇∘e)| = {err:e} (scale {scale:e}), σ̇ {:?}, expected {:?}",
        d.sigma_dot,
        expected
    );
    Ok(())
}

proptest! {
    // A fixed seed: the same cases on every run and machine; change it to explore others.
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5717_e3a7),
        ..ProptestConfig::default()
    })]

    /// Fixed gains, the three laws: on the plant's trajectory σ̇ = −r(σ) at every sample and
    /// V̇ = −σᵀr(σ) < 0 (linear: ≤ −2 min Γ · V). Over the run, the logged V of the linear law
    /// stays under the envelope V₀ e^{−2 min Γ t} + the hold's O(dt) floor.
    #[test]
    fn fixed_gains_decrease_v_on_the_plant(
        law in law(), (alpha, gamma) in fixed_gains(), reference in reference(), off in offsets(),
    ) {
        let plant = plant(DisturbanceSchedule::none());
        let gains = Gains::Fixed(alpha, gamma);
        let log = run(&plant, NominalModel::new(plant.clone()), law, &gains, &reference,
            start(&reference, off), 150);
        let gmin = gamma.min();
        let v0 = 0.5 * derive(&log[0], &gains, law).sigma.norm_squared();
        for (k, s) in log.iter().enumerate() {
            let d = derive(s, &gains, law);
            check_reaching_law(&d, k)?;
            let v = 0.5 * d.sigma.norm_squared();
            let vdot = d.sigma.dot(&d.sigma_dot);
            let promised = promised_vdot(&d);
            prop_assert!((vdot - promised).abs() <= 1e-9 * (1.0 + promised.abs()) * (1.0 + d.sigma.amax()),
                "sample {k}: V̇ {vdot:e} vs promised {promised:e}");
            if d.sigma.amax() > 1e-9 {
                prop_assert!(vdot < 0.0, "sample {k}: V̇ = {vdot:e} for σ = {:?}", d.sigma);
            }
            if law == ReachingLaw::Linear {
                prop_assert!(vdot <= -2.0 * gmin * v * (1.0 - 1e-9) + 1e-15,
                    "sample {k}: V̇ {vdot:e} > −2 min Γ V = {:e}", -2.0 * gmin * v);
                // The held command makes each step an Euler step of σ̇ = −Γσ, (1 − Γdt) ≤
                // e^{−Γdt}, and the hold's drift adds O(dt²) to σ each step, which slows the
                // sampled decay a little below the continuous rate (by up to 0.03 % of |σ| in
                // 3 000 random cases at the full rate). The envelope allows 90 % of the rate and
                // an absolute floor of 1.5e-4; a law of the wrong sign leaves it by orders of
                // magnitude.
                let bound = (2.0 * v0).sqrt() * (-0.9 * gmin * s.t).exp() + 1.5e-4;
                let norm = d.sigma.norm();
                prop_assert!(norm <= bound, "sample {k}: |σ| {norm:e} above the envelope {bound:e}");
            }
        }
    }

    /// Fuzzy α (and Γ): σ̇ = −r(σ) + α̇∘e at every sample of the plant's trajectory; where
    /// |α̇ᵢeᵢ| < rᵢ(σ)·sign(σᵢ) in every channel (the bound the proof needs), V̇ < 0.
    #[test]
    fn fuzzy_gains_decrease_v_where_the_alpha_rate_is_dominated(
        law in law(), which in 0..3usize, reference in reference(), off in offsets(),
    ) {
        let plant = plant(DisturbanceSchedule::none());
        let gains = paper_fuzzy(which != 1, which != 0);
        let log = run(&plant, NominalModel::new(plant.clone()), law, &gains, &reference,
            start(&reference, off), 150);
        let mut dominated = 0;
        for (k, s) in log.iter().enumerate() {
            let d = derive(s, &gains, law);
            check_reaching_law(&d, k)?;
            let vdot = d.sigma.dot(&d.sigma_dot);
            let bound_holds = (0..6).all(|i| {
                d.sigma[i] == 0.0 || (d.alpha_dot[i] * d.e[i]).abs() < d.r[i] * d.sigma[i].signum()
            });
            if bound_holds && d.sigma.amax() > 1e-9 {
                dominated += 1;
                prop_assert!(vdot < 0.0, "sample {k}: V̇ = {vdot:e} although the α̇ term is dominated");
            }
            // V̇ = −σᵀr + σᵀ(α̇∘e): the α̇ term is the whole difference from the fixed-gain rate.
            let with_alpha_rate = promised_vdot(&d) + d.sigma.dot(&d.alpha_dot.component_mul(&d.e));
            prop_assert!((vdot - with_alpha_rate).abs()
                <= 1e-9 * (1.0 + with_alpha_rate.abs()) * (1.0 + d.sigma.amax()));
        }
        // A case where the bound never holds exercises nothing: proptest draws another.
        prop_assume!(dominated > 0, "no sample where the bound holds");
    }
}

/// Runs the mismatched loop with the sign law and Γ, and checks σ̇ = −s∘r(σ) + d at every sample
/// (d as in the module documentation); returns per sample (σ, σ̇, d, B, s∘Γ).
type Mismatch = Vec<(
    Vector6<f64>,
    Vector6<f64>,
    Vector6<f64>,
    Vector6<f64>,
    Vector6<f64>,
)>;

fn mismatch_run(
    mass_scale: f64,
    inertia_scale: f64,
    force: [f64; 3],
    gamma: Vector6<f64>,
    reference: &Sine,
    x0: (Vector6<f64>, Vector6<f64>),
) -> Result<Mismatch, TestCaseError> {
    let specs: Vec<DisturbanceSpec> = [
        WrenchComponent::Fx,
        WrenchComponent::Fy,
        WrenchComponent::Fz,
    ]
    .into_iter()
    .zip(force)
    .filter(|(_, a)| *a != 0.0)
    .map(|(c, a)| DisturbanceSpec::square(c, 0.0, 10.0, a, 0.037))
    .collect();
    let plant = plant(DisturbanceSchedule::new(specs).unwrap());
    let model = NominalModel::perturbed(&plant, mass_scale, inertia_scale).unwrap();
    let alpha = Vector6::repeat(5.0);
    let gains = Gains::Fixed(alpha, gamma);
    let law = ReachingLaw::Sign;
    let log = run(&plant, model, law, &gains, reference, x0, 150);
    let s = Vector6::new(
        mass_scale,
        mass_scale,
        mass_scale,
        inertia_scale,
        inertia_scale,
        inertia_scale,
    );
    let m = plant.params().mass;
    let mut out = Vec::with_capacity(log.len());
    for (k, sample) in log.iter().enumerate() {
        let d = derive(sample, &gains, law);
        let terms = plant.terms(&sample.q, &sample.qd).unwrap();
        let minv = terms.mass.try_inverse().unwrap();
        let bias = minv * (terms.coriolis + terms.gravity);
        let a0 = sample.r.qdd + alpha.component_mul(&(sample.r.qd - sample.qd));
        let w = plant.disturbance().wrench(sample.t);
        let fd = Vector6::new(w[0] / m, w[1] / m, w[2] / m, 0.0, 0.0, 0.0);
        let one_minus_s = Vector6::repeat(1.0) - s;
        let dist = one_minus_s.component_mul(&(a0 + bias)) - fd;
        let bound = one_minus_s.abs().component_mul(&(a0.abs() + bias.abs()))
            + Vector6::new(
                force[0].abs() / m,
                force[1].abs() / m,
                force[2].abs() / m,
                0.0,
                0.0,
                0.0,
            );
        let expected = -s.component_mul(&d.r) + dist;
        let err = (d.sigma_dot - expected).amax();
        prop_assert!(
            err <= 1e-9 * (1.0 + expected.amax() + d.r.amax()),
            "sample {k}: σ̇ {:?} vs −s∘r + d {:?}",
            d.sigma_dot,
            expected
        );
        out.push((d.sigma, d.sigma_dot, dist, bound, s.component_mul(&gamma)));
    }
    Ok(out)
}

fn scales() -> impl Strategy<Value = (f64, f64)> {
    (0.8..=1.2f64, 0.8..=1.2f64)
}

proptest! {
    // A fixed seed: the same cases on every run and machine; change it to explore others.
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5717_e3a7),
        ..ProptestConfig::default()
    })]

    /// Mass and inertia off by up to ±20 % and a square-wave force of up to 5 N per axis: where
    /// sᵢΓᵢ exceeds the bound Bᵢ, σᵢσ̇ᵢ ≤ −(sᵢΓᵢ − Bᵢ)|σᵢ| (the reaching condition at its rate).
    #[test]
    fn mismatch_reaching_condition_holds_where_gamma_exceeds_the_bound(
        (sm, si) in scales(), force in proptest::array::uniform3(-5.0..=5.0f64),
        reference in reference(), off in offsets(),
    ) {
        let gamma = Vector6::new(15.0, 15.0, 15.0, 30.0, 30.0, 30.0);
        let run = mismatch_run(sm, si, force, gamma, &reference, start(&reference, off))?;
        let mut exceeded = 0;
        for (k, (sigma, sigma_dot, dist, bound, sg)) in run.iter().enumerate() {
            for i in 0..6 {
                prop_assert!(dist[i].abs() <= bound[i] * (1.0 + 1e-12) + 1e-12,
                    "sample {k} channel {i}: |d| {} above the bound {}", dist[i], bound[i]);
                if sg[i] > bound[i] && sigma[i] != 0.0 {
                    exceeded += 1;
                    let rate = -(sg[i] - bound[i]) * sigma[i].abs();
                    prop_assert!(sigma[i] * sigma_dot[i] <= rate * (1.0 - 1e-9),
                        "sample {k} channel {i}: σσ̇ = {} > {rate}", sigma[i] * sigma_dot[i]);
                }
            }
        }
        prop_assert!(exceeded > 0);
    }

    /// The same loop with Γ below the bound: wherever sign(σᵢ) dᵢ > sᵢΓᵢ the reaching condition
    /// fails (σᵢσ̇ᵢ > 0), and with the mass underestimated by ≥ 10 % and Γ_z = 0.3 it does fail
    /// (the gravity mismatch (1 − s_m) g alone exceeds s_m Γ_z).
    #[test]
    fn mismatch_reaching_condition_fails_where_gamma_is_below_the_bound(
        sm in 0.8..=0.9f64, si in 0.8..=1.2f64, reference in reference(), off in offsets(),
    ) {
        let gamma = Vector6::new(15.0, 15.0, 0.3, 30.0, 30.0, 30.0);
        let run = mismatch_run(sm, si, [0.0; 3], gamma, &reference, start(&reference, off))?;
        let mut failed = 0;
        for (k, (sigma, sigma_dot, dist, _, sg)) in run.iter().enumerate() {
            for i in 0..6 {
                if sigma[i] != 0.0 && sigma[i].signum() * dist[i] > sg[i] {
                    failed += 1;
                    prop_assert!(sigma[i] * sigma_dot[i] > 0.0,
                        "sample {k} channel {i}: σσ̇ = {} although sign(σ)d = {} > sΓ = {}",
                        sigma[i] * sigma_dot[i], sigma[i].signum() * dist[i], sg[i]);
                }
            }
        }
        prop_assert!(failed > 0, "the reaching condition never failed");
    }
}
