//! The scene's geometry, shared by every encoder: the platform's orientation as a
//! quaternion, the legs' ends, the outlines of the base and the platform, and the colour of a
//! leg by its force.

use nalgebra::{Vector3, Vector6};

/// The unit quaternion `[x, y, z, w]` of SPEC §2's rotation R = Rz(ψ)·Ry(θ)·Rx(φ) for
/// η = [φ, θ, ψ]: q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ), with w ≥ 0.
pub fn quaternion_zyx(phi: f64, theta: f64, psi: f64) -> [f64; 4] {
    let (sx, cx) = (0.5 * phi).sin_cos();
    let (sy, cy) = (0.5 * theta).sin_cos();
    let (sz, cz) = (0.5 * psi).sin_cos();
    let q = [
        sx * cy * cz - cx * sy * sz,
        cx * sy * cz + sx * cy * sz,
        cx * cy * sz - sx * sy * cz,
        cx * cy * cz + sx * sy * sz,
    ];
    if q[3] < 0.0 { q.map(|c| -c) } else { q }
}

/// The translation and quaternion of a pose q = [x, y, z, φ, θ, ψ].
pub fn transform(q: &[f64; 6]) -> ([f64; 3], [f64; 4]) {
    ([q[0], q[1], q[2]], quaternion_zyx(q[3], q[4], q[5]))
}

/// The base ends aᵢ of the legs expressed in the platform frame of pose q: Rᵀ(aᵢ − p). With
/// the platform ends bᵢ (constant in that frame), they draw the legs as children of the
/// platform's transform.
pub fn base_ends_in_platform(q: &[f64; 6], base: &[[f64; 3]; 6]) -> [[f64; 3]; 6] {
    let pose = Vector6::from_column_slice(q);
    let p = Vector3::new(pose[0], pose[1], pose[2]);
    let r = stewart_kinematics::rotation(&Vector3::new(pose[3], pose[4], pose[5]));
    base.map(|a| {
        let v = r.transpose() * (Vector3::from(a) - p);
        [v.x, v.y, v.z]
    })
}

/// The platform ends p + R·bᵢ of the legs in frame A.
pub fn platform_ends_in_base(q: &[f64; 6], platform: &[[f64; 3]; 6]) -> [[f64; 3]; 6] {
    let p = Vector3::new(q[0], q[1], q[2]);
    let r = stewart_kinematics::rotation(&Vector3::new(q[3], q[4], q[5]));
    platform.map(|b| {
        let v = p + r * Vector3::from(b);
        [v.x, v.y, v.z]
    })
}

/// The six points in the order of their angle about their centroid in the xy plane, closed
/// (the first point again at the end): the outline of the base or the platform.
pub fn outline(points: &[[f64; 3]; 6]) -> Vec<[f64; 3]> {
    let (cx, cy) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p[0] / 6.0, y + p[1] / 6.0));
    let mut order: Vec<usize> = (0..6).collect();
    let angle = |i: usize| (points[i][1] - cy).atan2(points[i][0] - cx);
    order.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)));
    let mut out: Vec<[f64; 3]> = order.iter().map(|&i| points[i]).collect();
    out.push(points[order[0]]);
    out
}

/// Compression (negative force) in blue, no force in grey, tension in red.
const COLD: [f64; 3] = [33.0, 102.0, 172.0];
const NEUTRAL: [f64; 3] = [190.0, 190.0, 190.0];
const WARM: [f64; 3] = [178.0, 24.0, 43.0];

/// The RGBA colour of a leg carrying `force` on the scale ±`range` (clamped at its ends):
/// a linear blend from grey at 0 to blue at −range and red at +range.
pub fn force_colour(force: f64, range: f64) -> [u8; 4] {
    let u = if range > 0.0 && force.is_finite() {
        (force / range).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let end = if u < 0.0 { COLD } else { WARM };
    let a = u.abs();
    let mix = |k: usize| (NEUTRAL[k] + a * (end[k] - NEUTRAL[k])).round() as u8;
    [mix(0), mix(1), mix(2), 255]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, UnitQuaternion};

    /// The rotation matrix of a unit quaternion [x, y, z, w], from its definition.
    fn matrix_of(q: [f64; 4]) -> Matrix3<f64> {
        let [x, y, z, w] = q;
        Matrix3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        )
    }

    #[test]
    fn quaternion_rotates_as_the_zyx_matrix() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
        };
        for _ in 0..200 {
            let (phi, theta, psi) = (next(), next() / 2.0, next());
            let q = quaternion_zyx(phi, theta, psi);
            let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-15, "norm {norm}");
            assert!(q[3] >= 0.0);
            let r = stewart_kinematics::rotation(&Vector3::new(phi, theta, psi));
            let diff = (matrix_of(q) - r).abs().max();
            assert!(diff < 1e-14, "R differs by {diff}");
            // And nalgebra's own Euler composition agrees (an independent product).
            let uq = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), psi)
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), theta)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), phi);
            let c = uq.coords;
            let sign = if c.w < 0.0 { -1.0 } else { 1.0 };
            for (a, b) in q.iter().zip([c.x, c.y, c.z, c.w]) {
                assert!((a - sign * b).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn quaternion_of_single_axis_turns() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let close = |a: [f64; 4], b: [f64; 4]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15);
        assert!(close(quaternion_zyx(0.0, 0.0, 0.0), [0.0, 0.0, 0.0, 1.0]));
        let quarter = std::f64::consts::FRAC_PI_2;
        assert!(close(quaternion_zyx(quarter, 0.0, 0.0), [h, 0.0, 0.0, h]));
        assert!(close(quaternion_zyx(0.0, quarter, 0.0), [0.0, h, 0.0, h]));
        assert!(close(quaternion_zyx(0.0, 0.0, quarter), [0.0, 0.0, h, h]));
    }

    #[test]
    fn leg_ends_round_trip_between_frames() {
        let base = [
            [0.1, 0.0, 0.0],
            [0.0, 0.2, 0.0],
            [-0.1, 0.0, 0.01],
            [0.0, -0.2, 0.0],
            [0.05, 0.05, 0.0],
            [-0.05, 0.05, 0.0],
        ];
        let q = [0.01, -0.02, 0.3, 0.1, -0.05, 0.2];
        let in_platform = base_ends_in_platform(&q, &base);
        // Mapped back to frame A by p + R·v, each is its base anchor again.
        let back = platform_ends_in_base(&q, &in_platform);
        for (a, b) in base.iter().zip(back) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-15);
            }
        }
        // The leg length is the same in either frame.
        let tips = platform_ends_in_base(&q, &base);
        for i in 0..6 {
            let d_a: f64 = (0..3)
                .map(|k| (tips[i][k] - base[i][k]).powi(2))
                .sum::<f64>()
                .sqrt();
            let d_p: f64 = (0..3)
                .map(|k| (base[i][k] - in_platform[i][k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!((d_a - d_p).abs() < 1e-15);
        }
    }

    #[test]
    fn outline_is_closed_and_goes_round() {
        let pts = [
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.7, 0.7, 0.0],
            [-0.7, -0.7, 0.0],
        ];
        let o = outline(&pts);
        assert_eq!(o.len(), 7);
        assert_eq!(o[0], o[6]);
        let angles: Vec<f64> = o[..6].iter().map(|p| p[1].atan2(p[0])).collect();
        assert!(angles.windows(2).all(|w| w[0] < w[1]), "{angles:?}");
    }

    #[test]
    fn force_colours_span_the_scale() {
        assert_eq!(force_colour(0.0, 10.0), [190, 190, 190, 255]);
        assert_eq!(force_colour(10.0, 10.0), [178, 24, 43, 255]);
        assert_eq!(force_colour(-25.0, 10.0), [33, 102, 172, 255]);
        assert_eq!(force_colour(5.0, 10.0), [184, 107, 117, 255]);
        assert_eq!(force_colour(f64::NAN, 10.0), [190, 190, 190, 255]);
    }
}
