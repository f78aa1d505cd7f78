//! Physical bodies (SPEC §13): the inertia check, the shapes and their composition against
//! clouds of point masses with the same second moments, computed without the parallel-axis
//! theorem.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use proptest::prelude::*;
use stewart_dynamics::{
    DisturbanceSchedule, InertiaError, RigidBody, RigidBodyParams, StewartPlatform, check_inertia,
    check_principal_inertia,
};
use stewart_kinematics::Geometry;

/// Point masses (mass, position in the platform frame).
type Cloud = Vec<(f64, Vector3<f64>)>;

fn rotation(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let axis = Vector3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos());
    nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), c).into_inner()
}

/// A uniform box [a, b, c] as 8 point masses at the 2-point Gauss–Legendre nodes of each
/// edge, ±e/(2√3): exact for every second moment of the box.
fn box_cloud(mass: f64, edges: [f64; 3]) -> Cloud {
    let node = |e: f64, s: usize| if s == 0 { -e } else { e } / (2.0 * 3f64.sqrt());
    let mut cloud = Vec::new();
    for i in 0..8 {
        let p = Vector3::new(
            node(edges[0], i & 1),
            node(edges[1], (i >> 1) & 1),
            node(edges[2], (i >> 2) & 1),
        );
        cloud.push((mass / 8.0, p));
    }
    cloud
}

/// A uniform cylinder (axis z) as point masses: a ring of radius r/√2 (so that the mean of
/// x² is r²/4, the disc's) with 5 equally spaced points, at the two Gauss nodes ±h/(2√3).
fn cylinder_cloud(mass: f64, radius: f64, height: f64) -> Cloud {
    let mut cloud = Vec::new();
    for k in 0..5 {
        let angle = 2.0 * std::f64::consts::PI * k as f64 / 5.0 + 0.3;
        for z in [-1.0, 1.0] {
            let p = Vector3::new(
                radius / 2f64.sqrt() * angle.cos(),
                radius / 2f64.sqrt() * angle.sin(),
                z * height / (2.0 * 3f64.sqrt()),
            );
            cloud.push((mass / 10.0, p));
        }
    }
    cloud
}

fn placed(cloud: Cloud, r: &Matrix3<f64>, com: &Vector3<f64>) -> Cloud {
    cloud.into_iter().map(|(m, p)| (m, r * p + com)).collect()
}

/// Mass, centre of mass and the inertia about it, summed point by point.
fn cloud_body(cloud: &Cloud) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mass: f64 = cloud.iter().map(|(m, _)| m).sum();
    let com = cloud.iter().map(|(m, p)| p * *m).sum::<Vector3<f64>>() / mass;
    let mut inertia = Matrix3::zeros();
    for (m, p) in cloud {
        let d = p - com;
        for r in 0..3 {
            for c in 0..3 {
                let delta = if r == c { d.norm_squared() } else { 0.0 };
                inertia[(r, c)] += m * (delta - d[r] * d[c]);
            }
        }
    }
    (mass, com, inertia)
}

fn rel(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// One shape, rotated and placed: the body and its cloud.
#[derive(Debug, Clone)]
struct Shape {
    mass: f64,
    kind: Kind,
    angles: (f64, f64, f64),
    com: Vector3<f64>,
}

#[derive(Debug, Clone)]
enum Kind {
    Box([f64; 3]),
    Cylinder(f64, f64),
}

impl Shape {
    fn rotation(&self) -> Matrix3<f64> {
        rotation(self.angles.0, self.angles.1, self.angles.2)
    }

    fn body(&self) -> RigidBody {
        let body = match self.kind {
            Kind::Box(e) => RigidBody::box_body(self.mass, e),
            Kind::Cylinder(r, h) => RigidBody::cylinder(self.mass, r, h),
        }
        .unwrap();
        let r = self.rotation();
        RigidBody::new(self.mass, self.com, r * body.inertia() * r.transpose()).unwrap()
    }

    fn cloud(&self) -> Cloud {
        let local = match self.kind {
            Kind::Box(e) => box_cloud(self.mass, e),
            Kind::Cylinder(r, h) => cylinder_cloud(self.mass, r, h),
        };
        placed(local, &self.rotation(), &self.com)
    }
}

fn shape() -> impl Strategy<Value = Shape> {
    let kind = prop_oneof![
        proptest::array::uniform3(0.01..0.4f64).prop_map(Kind::Box),
        (0.01..0.2f64, 0.0..0.3f64).prop_map(|(r, h)| Kind::Cylinder(r, h)),
    ];
    (
        0.05..5.0f64,
        kind,
        (0.0..3.2f64, 0.0..6.3f64, -3.2..3.2f64),
        proptest::array::uniform3(-0.1..0.1f64),
    )
        .prop_map(|(mass, kind, angles, com)| Shape {
            mass,
            kind,
            angles,
            com: Vector3::from(com),
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// A shape's body has the inertia of its Gauss cloud, and the composition of three shapes
    /// equals the inertia of the union of their clouds about the union's centre of mass.
    #[test]
    fn composition_equals_the_union_of_point_clouds(a in shape(), b in shape(), c in shape()) {
        for s in [&a, &b, &c] {
            let (m, com, inertia) = cloud_body(&s.cloud());
            let body = s.body();
            prop_assert!((m - body.mass()).abs() <= 1e-14 * m);
            prop_assert!((com - body.com()).norm() <= 1e-14);
            prop_assert!(rel(body.inertia(), &inertia) <= 1e-12, "{s:?}");
        }
        let union: Cloud = a.cloud().into_iter().chain(b.cloud()).chain(c.cloud()).collect();
        let (m, com, inertia) = cloud_body(&union);
        let combined = a.body().combine(&b.body()).combine(&c.body());
        prop_assert!((combined.mass() - m).abs() <= 1e-14 * m);
        prop_assert!((combined.com() - com).norm() <= 1e-14);
        prop_assert!(rel(combined.inertia(), &inertia) <= 1e-12,
            "{} vs {}", combined.inertia(), inertia);
        // The combined body is a body.
        prop_assert!(check_inertia(combined.inertia()).is_ok());
    }

    /// Composition about P and then shifted to the centre of mass, the other way round.
    #[test]
    fn composition_equals_summing_about_p_and_shifting(a in shape(), b in shape()) {
        let (ba, bb) = (a.body(), b.body());
        let about_p = |body: &RigidBody| {
            let c = body.com();
            body.inertia() + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * body.mass()
        };
        let m = ba.mass() + bb.mass();
        let c = (ba.com() * ba.mass() + bb.com() * bb.mass()) / m;
        let i_p = about_p(&ba) + about_p(&bb);
        let i_c = i_p - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
        let combined = ba.combine(&bb);
        prop_assert!(rel(combined.inertia(), &i_c) <= 1e-10);
        prop_assert!(rel(&combined.inertia_about(&Vector3::zeros()), &i_p) <= 1e-12);
    }

    /// (a + b) + c = a + (b + c) and a + b = b + a.
    #[test]
    fn composition_is_associative_and_commutative(a in shape(), b in shape(), c in shape()) {
        let (a, b, c) = (a.body(), b.body(), c.body());
        let left = a.combine(&b).combine(&c);
        let right = a.combine(&b.combine(&c));
        prop_assert!((left.mass() - right.mass()).abs() <= 1e-14 * left.mass());
        prop_assert!((left.com() - right.com()).norm() <= 1e-15);
        prop_assert!(rel(left.inertia(), right.inertia()) <= 1e-12);
        let ab = a.combine(&b);
        let ba = b.combine(&a);
        prop_assert!(rel(ab.inertia(), ba.inertia()) <= 1e-14);
    }

    /// A box cut into n slabs along one axis, each placed at its centre, recombines to the
    /// whole box.
    #[test]
    fn slabs_of_a_box_recombine_to_the_box(edges in proptest::array::uniform3(0.01..0.5f64),
                                           mass in 0.1..10.0f64, axis in 0usize..3, n in 2usize..7) {
        let whole = RigidBody::box_body(mass, edges).unwrap();
        let mut slab_edges = edges;
        slab_edges[axis] = edges[axis] / n as f64;
        let mut total: Option<RigidBody> = None;
        for k in 0..n {
            let mut centre = Vector3::zeros();
            centre[axis] = -edges[axis] / 2.0 + (k as f64 + 0.5) * slab_edges[axis];
            let slab = RigidBody::box_body(mass / n as f64, slab_edges).unwrap()
                .with_com(centre).unwrap();
            total = Some(match total {
                None => slab,
                Some(t) => t.combine(&slab),
            });
        }
        let total = total.unwrap();
        prop_assert!((total.mass() - mass).abs() <= 1e-14 * mass);
        prop_assert!(total.com().norm() <= 1e-15 * edges[axis].max(1.0));
        prop_assert!(rel(total.inertia(), whole.inertia()) <= 1e-12,
            "{} vs {}", total.inertia(), whole.inertia());
    }

    /// ±15 % on each principal moment of the paper's plate (the old realistic study's draws):
    /// refused exactly when one moment exceeds the sum of the other two, with its values.
    #[test]
    fn scaled_plates_are_refused_exactly_when_they_break_the_triangle(
        s in proptest::array::uniform3(0.85..1.15f64)
    ) {
        let moments = Vector3::new(0.0025 * s[0], 0.0025 * s[1], 0.005 * s[2]);
        let body = moments.z <= (moments.x + moments.y) * (1.0 + 1e-9);
        match check_principal_inertia(&moments) {
            Ok(()) => prop_assert!(body),
            Err(e) => {
                prop_assert!(!body);
                let is_z = matches!(e, InertiaError::NotABody { axis: 2, .. });
                prop_assert!(is_z, "{e:?}");
                let text = e.to_string();
                let expected = format!("inertia [{}, {}, {}] is not a body: I_z = {} > I_x + I_y = ",
                    moments.x, moments.y, moments.z, moments.z);
                prop_assert!(text.starts_with(&expected), "{text}");
            }
        }
    }

    /// A rotated plate stays on the boundary and passes; a rotated violation is still refused.
    #[test]
    fn rotation_does_not_change_the_verdict(angles in (0.0..3.2f64, 0.0..6.3f64, -3.2..3.2f64),
                                            excess in 1e-6..0.5f64) {
        let r = rotation(angles.0, angles.1, angles.2);
        let plate = Matrix3::from_diagonal(&Vector3::new(0.0025, 0.0025, 0.005));
        let (_, moments) = check_inertia(&(r * plate * r.transpose())).unwrap();
        prop_assert!((moments[2] - 0.005).abs() < 1e-15);
        let bad = Matrix3::from_diagonal(&Vector3::new(0.0025, 0.0025, 0.005 * (1.0 + excess)));
        let is_body_error = matches!(
            check_inertia(&(r * bad * r.transpose())),
            Err(InertiaError::NotABody { axis: 2, .. })
        );
        prop_assert!(is_body_error);
    }
}

/// The old realistic study drew a ±15 % scale per principal moment; these draws are not bodies.
#[test]
fn non_physical_draws_are_refused_with_their_values() {
    let cases = [
        (
            [0.00225, 0.0025, 0.0055],
            "I_z = 0.0055 > I_x + I_y = 0.00475",
        ),
        (
            [0.0025, 0.0025, 0.00575],
            "I_z = 0.00575 > I_x + I_y = 0.005",
        ),
        (
            [0.002125, 0.002875, 0.0051],
            "I_z = 0.0051 > I_x + I_y = 0.005",
        ),
    ];
    for (m, claim) in cases {
        let e = check_principal_inertia(&Vector3::from(m)).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "inertia [{}, {}, {}] is not a body: {claim}",
                m[0], m[1], m[2]
            )
        );
    }
    for m in [[0.0025, 0.0025, 0.005], [0.002875, 0.002125, 0.005]] {
        assert!(check_principal_inertia(&Vector3::from(m)).is_ok(), "{m:?}");
    }
}

/// A moment beyond the sum of the other two is refused on whichever axis it is, naming that
/// axis and the other two.
#[test]
fn each_axis_s_triangle_is_checked_against_the_other_two() {
    let cases = [
        (0, [0.006, 0.002, 0.003], "I_x = 0.006 > I_y + I_z = 0.005"),
        (1, [0.002, 0.006, 0.003], "I_y = 0.006 > I_x + I_z = 0.005"),
        (2, [0.002, 0.003, 0.006], "I_z = 0.006 > I_x + I_y = 0.005"),
    ];
    for (axis, m, claim) in cases {
        let e = check_principal_inertia(&Vector3::from(m)).unwrap_err();
        assert!(
            matches!(e, InertiaError::NotABody { axis: a, .. } if a == axis),
            "{e:?}"
        );
        assert!(e.to_string().ends_with(claim), "{e}");
    }
}

/// The paper's plate with a box payload, through `platform_parts`, gives the plant the
/// spatial inertia at P of the union of the two clouds: at a level pose (E = R = 1) the
/// plant's M(q) is [[m 1, −m[c]ₓ], [m[c]ₓ, I_P]].
#[test]
fn a_composed_body_plugs_into_the_plant() {
    let plate = RigidBody::from_platform(&RigidBodyParams::paper(), None).unwrap();
    let payload = RigidBody::box_body(0.8, [0.08, 0.06, 0.04])
        .unwrap()
        .with_com(Vector3::new(0.01, -0.02, 0.03))
        .unwrap();
    let body = plate.combine(&payload);
    let (params, pl) = body.platform_parts(9.81);
    let plant = StewartPlatform::new(
        Geometry::paper(),
        params,
        100.0,
        DisturbanceSchedule::none(),
    )
    .unwrap()
    .with_payload(pl.unwrap())
    .unwrap();
    // The plate's cloud: any cloud with its second moments, e.g. the Gauss cloud of the flat
    // square with m/12 (b² + c², a² + c², a² + b²) = (0.0025, 0.0025, 0.005), c = 0.
    let m0: f64 = 1.1324;
    let a = (12.0 * 0.0025 / m0).sqrt();
    let cloud: Cloud = box_cloud(m0, [a, a, 0.0])
        .into_iter()
        .chain(placed(
            box_cloud(0.8, [0.08, 0.06, 0.04]),
            &Matrix3::identity(),
            &Vector3::new(0.01, -0.02, 0.03),
        ))
        .collect();
    let mass: f64 = cloud.iter().map(|(m, _)| m).sum();
    let h = cloud.iter().map(|(m, p)| p * *m).sum::<Vector3<f64>>();
    let i_p = cloud
        .iter()
        .map(|(m, p)| (Matrix3::identity() * p.norm_squared() - p * p.transpose()) * *m)
        .sum::<Matrix3<f64>>();
    let sk = Matrix3::new(0.0, -h.z, h.y, h.z, 0.0, -h.x, -h.y, h.x, 0.0);
    let mut spatial = Matrix6::zeros();
    spatial
        .fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * mass));
    spatial.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-sk));
    spatial.fixed_view_mut::<3, 3>(3, 0).copy_from(&sk);
    spatial.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_p);
    let q = Vector6::new(0.0, 0.0, 0.25, 0.0, 0.0, 0.0);
    let terms = plant.terms(&q, &Vector6::zeros()).unwrap();
    assert!((mass - body.mass()).abs() < 1e-15);
    let err = (terms.mass - spatial).norm() / spatial.norm();
    assert!(
        err < 1e-12,
        "M(q) off by {err}: {} vs {spatial}",
        terms.mass
    );
    // Gravity acts at the combined centre of mass: G = [0, 0, m g, m g (c × ẑ)].
    let c = body.com();
    let g = Vector6::new(
        0.0,
        0.0,
        mass * 9.81,
        c.y * mass * 9.81,
        -c.x * mass * 9.81,
        0.0,
    );
    assert!((terms.gravity - g).norm() < 1e-12 * g.norm());
}
