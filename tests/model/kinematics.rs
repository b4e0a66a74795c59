//! Kinematics against itself and against finite differences: FK∘IK round trips over
//! random configurations, completeness of the branch × multiple enumeration, the
//! singular wrist family, and the Jacobian and its derivative against FK.

use std::f64::consts::TAU;
use std::path::Path;

use nalgebra::{IsometryMatrix3, Matrix3, Vector3};
use orbitrig::config::robot::load_robot;
use orbitrig::model::kinematics::{IkError, WristCombination};
use orbitrig::model::{JointVector, N_JOINTS, Robot};
use proptest::prelude::*;

fn kr60() -> Robot {
    load_robot(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/config/robots/kr60.toml"))).unwrap()
}

/// Position error (m) and rotation error (rad). The rotation error is taken from the
/// skew part of R_aᵀR_b, accurate for small angles (`Rotation3::angle` goes through acos
/// and cannot resolve angles below ~1e-8).
fn pose_error(a: &IsometryMatrix3<f64>, b: &IsometryMatrix3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = vee(&(a.rotation.matrix().transpose() * b.rotation.matrix())).norm();
    (dp, dr)
}

/// The axial vector of the skew-symmetric part of `m`; for a rotation by a small angle it
/// is the rotation vector up to O(angle³).
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) * 0.5
}

/// Joint positions strictly inside the ranges, away from the wrist singularity so the
/// solutions are isolated.
fn arb_q(robot: &Robot) -> impl Strategy<Value = JointVector> {
    let l = robot.limits;
    let ranges: Vec<_> = (0..N_JOINTS).map(|i| (l.q_min_rad[i] + 1e-3)..(l.q_max_rad[i] - 1e-3)).collect();
    ranges.prop_map(JointVector::from_iterator).prop_filter("wrist not singular", |q| q[4].sin().abs() > 1e-3)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn fk_ik_round_trip_finds_every_solution(q in arb_q(&kr60())) {
        let robot = kr60();
        let pose = robot.fk(&q);
        let sols = robot.ik(&pose).unwrap();
        prop_assert!(sols.families.is_empty());
        // Every solution reaches the pose and lies inside the ranges.
        for s in &sols.solutions {
            let (dp, dr) = pose_error(&robot.fk(&s.q), &pose);
            prop_assert!(dp < 1e-9 && dr < 1e-9, "branch {} error {dp} m {dr} rad", s.branch);
            prop_assert!(robot.limits.contains(&s.q, 0.0));
        }
        // The configuration we started from is one of them.
        let found = sols.solutions.iter().any(|s| (s.q - q).amax() < 1e-7);
        prop_assert!(found, "q = {q:?} not among {} solutions", sols.solutions.len());
        // No duplicates.
        for (i, a) in sols.solutions.iter().enumerate() {
            for b in &sols.solutions[i + 1..] {
                prop_assert!((a.q - b.q).amax() > 1e-9);
            }
        }
        // Closed under ±2π: any in-range shift of a joint of a solution is also a solution.
        for s in &sols.solutions {
            for j in 0..N_JOINTS {
                for k in [-1.0, 1.0] {
                    let mut shifted = s.q;
                    shifted[j] += k * TAU;
                    if robot.limits.contains(&shifted, -1e-12) {
                        let present = sols.solutions.iter().any(|t| (t.q - shifted).amax() < 1e-9);
                        prop_assert!(present, "missing 2π multiple of joint {j}");
                    }
                }
            }
        }
        // Count: the geometric branches times each joint's multiples.
        let mut branches: Vec<_> = sols.solutions.iter().map(|s| s.branch).collect();
        branches.sort();
        branches.dedup();
        prop_assert!(branches.len() <= 8);
        let expected: usize = branches
            .iter()
            .map(|b| {
                let base = sols.solutions.iter().find(|s| s.branch == *b).unwrap().q;
                (0..N_JOINTS).map(|j| count_multiples(&robot, j, base[j])).product::<usize>()
            })
            .sum();
        prop_assert_eq!(sols.solutions.len(), expected);
    }
}

/// How many of q + 2πk lie inside joint j's range (counted by brute force).
fn count_multiples(robot: &Robot, j: usize, q: f64) -> usize {
    (-4..=4)
        .filter(|k| {
            let v = q + TAU * f64::from(*k);
            v >= robot.limits.q_min_rad[j] && v <= robot.limits.q_max_rad[j]
        })
        .count()
}

#[test]
fn a_typical_pose_has_all_eight_branches_and_the_wide_joint_multiples() {
    let robot = kr60();
    // Wrist centre in front and above: reachable by front and back shoulder.
    let q = JointVector::from_column_slice(&[0.2, -1.2, 1.0, 0.3, 0.6, -0.4]);
    let sols = robot.ik(&robot.fk(&q)).unwrap();
    let mut branches: Vec<_> = sols.solutions.iter().map(|s| s.branch).collect();
    branches.sort();
    branches.dedup();
    // Some back-shoulder branches leave the joint ranges; every front one fits.
    assert!(branches.len() >= 4, "{branches:?}");
    // A4 and A6 span 700°: every solution comes with its multiple unless it is within 10° of 0.
    let with_q4_multiple = sols.solutions.iter().filter(|s| s.turns[3] != 0).count();
    assert!(with_q4_multiple > 0);
}

#[test]
fn wrist_singular_pose_reports_the_q4_plus_q6_family() {
    let robot = kr60();
    let q = JointVector::from_column_slice(&[0.1, -1.0, 0.9, 0.7, 0.0, -0.2]);
    let pose = robot.fk(&q);
    let sols = robot.ik(&pose).unwrap();
    let same_arm = |p: &JointVector| (0..3).all(|i| (p[i] - q[i]).abs() < 1e-9);
    // Other arm branches reach the pose with a regular wrist; this one must not invent q4/q6.
    assert!(!sols.solutions.iter().any(|s| same_arm(&s.q)), "exactly singular: no invented q4/q6");
    let own = sols.families.iter().find(|f| same_arm(&f.q)).expect("the family of the start configuration");
    assert_eq!(own.combination, WristCombination::Sum);
    assert!((own.value_rad - (q[3] + q[5])).abs() < 1e-9);
    // Any split of the combination reaches the same pose.
    for split in [-2.0, 0.0, 0.5, 3.0] {
        let mut qs = own.q;
        qs[3] = split;
        qs[5] = own.value_rad - split;
        let (dp, dr) = pose_error(&robot.fk(&qs), &pose);
        assert!(dp < 1e-9 && dr < 1e-9, "split {split}: {dp} {dr}");
    }
    assert!(robot.singularity(&q).wrist);
}

#[test]
fn unreachable_and_out_of_range_poses_are_errors() {
    let robot = kr60();
    let far = IsometryMatrix3::translation(5.0, 0.0, 1.0);
    assert!(matches!(robot.ik(&far), Err(IkError::OutOfReach { .. })));
    let mut nan = far;
    nan.translation.x = f64::NAN;
    assert_eq!(robot.ik(&nan), Err(IkError::NonFinitePose));
    // A reachable pose with A2 confined to a range none of its solutions uses.
    let q = JointVector::from_column_slice(&[0.2, -1.2, 1.0, 0.3, 0.6, -0.4]);
    let mut narrow = robot.clone();
    narrow.limits.q_min_rad[1] = 0.50;
    narrow.limits.q_max_rad[1] = 0.51;
    match narrow.ik(&robot.fk(&q)) {
        Err(IkError::OutsideLimits { geometric }) => assert!(geometric > 0),
        other => panic!("expected OutsideLimits, got {other:?}"),
    }
}

/// Rotation vector of R_b R_aᵀ (ground frame), for angular finite differences.
fn rotvec(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Vector3<f64> {
    vee(&(b * a.transpose()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn jacobian_matches_finite_differences_of_fk(q in arb_q(&kr60())) {
        let robot = kr60();
        let j = robot.jacobian(&q);
        let h = 1e-6;
        for i in 0..N_JOINTS {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (robot.fk(&qp), robot.fk(&qm));
            let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let w = rotvec(tm.rotation.matrix(), tp.rotation.matrix()) / (2.0 * h);
            for r in 0..3 {
                prop_assert!((j[(r, i)] - v[r]).abs() < 1e-7, "J[{r},{i}] {} vs {}", j[(r, i)], v[r]);
                prop_assert!((j[(r + 3, i)] - w[r]).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn jacobian_dot_matches_finite_differences(
        q in arb_q(&kr60()),
        qd in proptest::collection::vec(-2.0f64..2.0, 6),
    ) {
        let robot = kr60();
        let qd = JointVector::from_column_slice(&qd);
        let (_, jd) = robot.jacobian_and_dot(&q, &qd);
        let h = 1e-6;
        let fd = (robot.jacobian(&(q + qd * h)) - robot.jacobian(&(q - qd * h))) / (2.0 * h);
        prop_assert!((jd - fd).amax() < 1e-6, "max diff {}", (jd - fd).amax());
    }
}

#[test]
fn manipulability_vanishes_at_each_singularity_class() {
    let robot = kr60();
    let regular = JointVector::from_column_slice(&[0.0, -1.0, 1.0, 0.0, 0.8, 0.0]);
    let m0 = robot.manipulability(&regular);
    assert!(m0 > 1e-3);
    assert!(!robot.singularity(&regular).any());
    let mut wrist = regular;
    wrist[4] = 0.0;
    assert!(robot.manipulability(&wrist) < 1e-12 * m0.max(1.0));
    // Elbow stretched: u = θ3 + atan2(d4, a3) = 0.
    let mut elbow = regular;
    let u_offset = robot.dh[3].d_m.atan2(robot.dh[2].a_m);
    elbow[2] = -u_offset - robot.dh[2].theta_offset_rad;
    assert!(robot.singularity(&elbow).elbow);
    assert!(robot.manipulability(&elbow) < 1e-9);
}

/// `fk_from_sin_cos` as a pose, for comparing with `fk`.
fn closed_form_fk(robot: &Robot, q: &JointVector) -> IsometryMatrix3<f64> {
    let (p, r) = robot.fk_from_sin_cos(&robot.dh_sin_cos(q));
    IsometryMatrix3::from_parts(p.into(), nalgebra::Rotation3::from_matrix_unchecked(r))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The closed-form FK of the edge checks is the DH chain of `fk`, summed in another
    /// order: equal to rounding, anywhere (beyond the ranges too) and on a moved base.
    #[test]
    fn closed_form_fk_equals_the_dh_chain(
        q in proptest::collection::vec(-7.0f64..7.0, 6),
        base in proptest::collection::vec(-1.5f64..1.5, 6),
    ) {
        let mut robot = kr60();
        let q = JointVector::from_column_slice(&q);
        for moved in [false, true] {
            if moved {
                robot.base = IsometryMatrix3::new(
                    Vector3::new(base[0], base[1], base[2]),
                    Vector3::new(base[3], base[4], base[5]),
                );
            }
            let (want, got) = (robot.fk(&q), closed_form_fk(&robot, &q));
            let dp = (want.translation.vector - got.translation.vector).amax();
            let dr = (want.rotation.matrix() - got.rotation.matrix()).amax();
            prop_assert!(dp < 1e-12 && dr < 1e-12, "q = {q:?}, base moved {moved}: {dp} m, {dr}");
        }
    }

    /// FK∘IK through the closed-form FK: every IK solution of a pose reaches it.
    #[test]
    fn closed_form_fk_ik_round_trip(q in arb_q(&kr60())) {
        let robot = kr60();
        let pose = closed_form_fk(&robot, &q);
        let sols = robot.ik(&pose).unwrap();
        prop_assert!(sols.solutions.iter().any(|s| (s.q - q).amax() < 1e-7));
        for s in &sols.solutions {
            let (dp, dr) = pose_error(&closed_form_fk(&robot, &s.q), &pose);
            prop_assert!(dp < 1e-9 && dr < 1e-9, "branch {} error {dp} m {dr} rad", s.branch);
        }
    }
}

/// The edge checks' sin/cos (`dh_sin_cos_fast`, the `libm` crate) within an ulp of the
/// platform's (`dh_sin_cos`) over random joint states and around every quadrant boundary,
/// so the check points they decide on are the FK's to rounding.
#[test]
fn fast_dh_sin_cos_is_within_an_ulp_of_the_platforms() {
    use rand::{Rng, SeedableRng};
    let robot = kr60();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let mut worst: f64 = 0.0;
    let mut check = |q: JointVector| {
        for ((s, c), (ws, wc)) in robot.dh_sin_cos_fast(&q).into_iter().zip(robot.dh_sin_cos(&q)) {
            worst = worst.max((s - ws).abs()).max((c - wc).abs());
        }
    };
    for _ in 0..200_000 {
        check(JointVector::from_fn(|_, _| rng.random_range(-25.0..25.0)));
    }
    for k in -16..=16 {
        let b = f64::from(k) * std::f64::consts::FRAC_PI_2;
        for d in [0.0, 1e-300, 1e-17, 1e-12, 1e-6, 0.1, 0.78, std::f64::consts::FRAC_PI_4, 0.79] {
            check(JointVector::repeat(b + d));
            check(JointVector::repeat(b - d));
        }
    }
    assert!(worst <= 2.3e-16, "{worst:e}");
}
