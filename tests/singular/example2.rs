//! Example 2 (§5.2, Table 3) on the real scenario file: the front/up branch is wrist
//! singular throughout, the affine F_D model is the RNEA, and the three decoupling
//! methods compare as the acceptance asks, every limit kept and the combination exact.

use crate::singular_support;

use orbitrig::model::JointVector;
use orbitrig::model::kinematics::ik::wrap_pi;
use orbitrig::model::kinematics::{Elbow, Shoulder, WristCombination};
use orbitrig::plan::singular::{
    Decoupled, FdModel, SplitGrid, dp_optimum, dp_optimum_to, genetic, global_optimum, linear_sweep,
    local_refine,
};

/// The full joint vector of a decoupled solution at sample k.
fn joints(model: &FdModel, d: &Decoupled, k: usize) -> JointVector {
    let mut q = model.stretch.arm_q_rad[k];
    q[3] = d.q4_rad[k];
    q[5] = d.q6_rad[k];
    q
}

#[test]
fn the_front_up_branch_is_wrist_singular_at_every_sample_and_others_are_not() {
    let (s, robot) = singular_support::scenario("example2.toml");
    let th = robot.singularity.wrist_q5_rad;
    for k in 0..=600 {
        let t = s.t_p_s * k as f64 / 600.0;
        let sols = robot.ik(&s.motion.flange(t, &robot.r_c_m()).pose).unwrap();
        let fam = sols
            .families
            .iter()
            .find(|f| f.branch.shoulder == Shoulder::Front && f.branch.elbow == Elbow::Up)
            .unwrap_or_else(|| panic!("t = {t}: no front/up family"));
        assert_eq!(fam.combination, WristCombination::Sum);
        assert!(robot.singularity(&fam.q).wrist);
        // The arm stays at q* (the derivation in the TOML comment).
        for (i, q) in [0.0, -0.7, 1.3].iter().enumerate() {
            assert!((fam.q[i] - q).abs() < 1e-9, "t = {t}: q{} = {}", i + 1, fam.q[i]);
        }
        // Q follows the spin: ψ(t) = 0.5e-4 t^4 deg.
        let psi = (0.5e-4 * t.powi(4)).to_radians();
        assert!(wrap_pi(fam.value_rad - psi).abs() < 1e-9, "t = {t}");
        // A non-singular alternative exists on another branch.
        assert!(sols.solutions.iter().any(|x| x.q[4].abs() > th));
    }
}

#[test]
fn the_affine_torque_model_reproduces_the_rnea() {
    let (_s, _robot, dynamics, model, settings) = singular_support::example2();
    let opt = global_optimum(&model, settings.sigma_range, &settings.dp_levels).unwrap();
    let d = model.decouple(&opt.optimum.u_rad_s).unwrap();
    let mut worst: f64 = 0.0;
    for k in (0..model.intervals.len()).step_by(7) {
        let [q, mut qd, mut qdd] = model.midpoint_state(&d, k);
        let m = &model.intervals[k];
        // Off the optimum too: other accelerations, speeds, and q4 positions.
        for (x, um, dq4) in [(0.0, 0.0, 0.0), (0.3, -0.2, 1.0), (-1.1, 0.7, -2.5), (0.05, 0.4, 3.0)] {
            let mut q = q;
            q[3] += dq4;
            q[5] -= dq4;
            qd[3] = um;
            qd[5] = m.qd_comb_mid_rad_s - um;
            qdd[3] = x;
            qdd[5] = m.qdd_comb_rad_s2 - x;
            let tau = dynamics.inverse_dynamics(&q, &qd, &qdd).total_nm;
            // torques(k, u0, u1) with (u1 − u0)/Δt = x and (u0 + u1)/2 = um.
            let (u0, u1) = (um - 0.5 * x * m.dt_s, um + 0.5 * x * m.dt_s);
            let [t4, t6] = model.torques(k, u0, u1);
            worst = worst.max((t4 - tau[3]).abs()).max((t6 - tau[5]).abs());
        }
    }
    assert!(worst < 1e-9, "affine model off the RNEA by {worst:e} N m");
    // And the energies agree: F_D of the wrist, and the whole arm (static here) adds nothing.
    let (all, wrist) = model.rnea_energy_j(&dynamics, &d);
    assert!((wrist - d.energy_j).abs() < 1e-9 * d.energy_j, "{wrist} vs {}", d.energy_j);
    assert!((all - wrist).abs() < 1e-6 * wrist, "arm joints should be at rest: {all} vs {wrist}");
}

#[test]
fn global_beats_ga_and_best_linear_with_every_limit_and_the_combination_exact() {
    let (s, robot, _dynamics, model, settings) = singular_support::example2();
    let global = global_optimum(&model, settings.sigma_range, &settings.dp_levels).unwrap();
    let linear = linear_sweep(&model, settings.lambda_cap, settings.lambda_step).unwrap();
    let ga = genetic(&model, &settings.ga);
    assert_eq!(ga.excess, 0.0, "the GA's best breaks a limit");
    let sols = [
        ("global", model.decouple(&global.optimum.u_rad_s).unwrap()),
        ("linear", model.decouple(&linear.u_rad_s).unwrap()),
        ("ga", model.decouple(&ga.u_rad_s).unwrap()),
    ];
    let e: Vec<f64> = sols.iter().map(|(_, d)| d.energy_j).collect();
    // The same energy model on the same samples for all three.
    assert_eq!(e[0], model.energy_j(&global.optimum.u_rad_s));
    assert_eq!(e[1], model.energy_j(&linear.u_rad_s));
    assert_eq!(e[2], ga.energy_j);
    assert!(e[0] <= e[1], "global {} > linear {}", e[0], e[1]);
    assert!(e[0] <= e[2], "global {} > GA {}", e[0], e[2]);
    let l = &robot.limits;
    for (name, d) in &sols {
        for k in 0..model.n_samples() {
            let q = joints(&model, d, k);
            // The combination equals Q, and FK(q) is the given flange pose.
            assert!((d.q4_rad[k] + d.q6_rad[k] - model.stretch.q_comb_rad[k]).abs() < 1e-9, "{name} k {k}");
            let want = s.motion.flange(model.stretch.t_s[k], &robot.r_c_m()).pose;
            let fk = robot.fk(&q);
            assert!((fk.translation.vector - want.translation.vector).norm() < 1e-9, "{name} k {k}");
            assert!((fk.rotation.matrix() - want.rotation.matrix()).amax() < 1e-9, "{name} k {k}");
            assert!(l.contains(&q, 0.0), "{name} k {k}: {q:?}");
            assert!(d.u_rad_s[k].abs() <= l.qd_max_rad_s[3] && d.qd6_rad_s[k].abs() <= l.qd_max_rad_s[5]);
        }
        for (k, m) in model.intervals.iter().enumerate() {
            let x = (d.u_rad_s[k + 1] - d.u_rad_s[k]) / m.dt_s;
            assert!(x.abs() <= l.qdd_max_rad_s2[3] && (m.qdd_comb_rad_s2 - x).abs() <= l.qdd_max_rad_s2[5]);
        }
    }
    // The GA's convergence curve never rises (elitism).
    assert!(ga.convergence.windows(2).all(|w| w[1] <= w[0]));
}

#[test]
fn an_independent_check_finds_nothing_better_by_more_than_a_tenth_of_a_percent() {
    let (_s, _robot, _dynamics, model, settings) = singular_support::example2();
    let global = global_optimum(&model, settings.sigma_range, &settings.dp_levels).unwrap();
    let e = global.optimum.energy_j;
    // A local optimizer off the grid, started from the global result.
    let (u, refined) = local_refine(&model, &global.optimum.u_rad_s, 1e-3, 1e-7);
    assert!(model.limit_excess(&u) == 0.0);
    assert!(refined <= e + 1e-15);
    assert!((e - refined) / e < 1e-3, "local refinement improved by {:.4} %", 100.0 * (e - refined) / e);
    // A finer grid.
    let levels = 2 * settings.dp_levels.last().unwrap() - 1;
    let (lo, hi) = settings.sigma_range;
    let finer = dp_optimum(&model, SplitGrid { sigma_min: lo, sigma_max: hi, levels }).unwrap();
    assert!(finer.energy_j <= e + 1e-12, "a nested finer grid cannot be worse");
    assert!((e - finer.energy_j) / e < 1e-3);
    // The convergence curve on nested grids never rises.
    assert!(global.convergence.windows(2).all(|w| w[1].1 <= w[0].1 + 1e-12), "{:?}", global.convergence);
}

#[test]
fn the_dp_equals_brute_force_on_a_small_grid() {
    let (_s, robot, dynamics, model, _settings) = singular_support::example2();
    // Six samples late in the motion (Q̇ large), five split levels: 5^6 profiles.
    let st = &model.stretch;
    let r = 100..106;
    let sub = orbitrig::plan::singular::CoupledStretch {
        t_s: st.t_s[r.clone()].to_vec(),
        branch: st.branch,
        combination: st.combination,
        q_comb_rad: st.q_comb_rad[r.clone()].to_vec(),
        qd_comb_rad_s: st.qd_comb_rad_s[r.clone()].to_vec(),
        arm_q_rad: st.arm_q_rad[r.clone()].to_vec(),
        arm_qd_rad_s: st.arm_qd_rad_s[r.clone()].to_vec(),
        arm_qdd_rad_s2: st.arm_qdd_rad_s2[r].to_vec(),
    };
    let m = FdModel::new(&robot, &dynamics, sub, 0.5).unwrap();
    let grid = SplitGrid { sigma_min: -0.2, sigma_max: 0.8, levels: 5 };
    let dp = dp_optimum(&m, grid).unwrap();
    let mut best = f64::INFINITY;
    for code in 0..5usize.pow(6) {
        let u: Vec<f64> = (0..6)
            .map(|k| grid.sigma(code / 5usize.pow(k as u32) % 5) * m.stretch.qd_comb_rad_s[k])
            .collect();
        if m.limit_excess(&u) == 0.0 {
            best = best.min(m.energy_j(&u));
        }
    }
    assert!((dp.energy_j - best).abs() < 1e-12 * best, "DP {} vs brute force {best}", dp.energy_j);
    assert!((m.energy_j(&dp.u_rad_s) - dp.energy_j).abs() < 1e-12 * best);
    // With both end speeds fixed off the grid (the join conditions of a merged stretch).
    let qd = &m.stretch.qd_comb_rad_s;
    let (u0, u5) = (0.31 * qd[0], 0.27 * qd[5]);
    let dp = dp_optimum_to(&m, grid, Some(u0), Some(u5)).unwrap();
    assert_eq!((dp.u_rad_s[0], dp.u_rad_s[5]), (u0, u5));
    let mut best = f64::INFINITY;
    for code in 0..5usize.pow(4) {
        let mut u = vec![u0; 6];
        for k in 1..5 {
            u[k] = grid.sigma(code / 5usize.pow(k as u32 - 1) % 5) * qd[k];
        }
        u[5] = u5;
        if m.limit_excess(&u) == 0.0 {
            best = best.min(m.energy_j(&u));
        }
    }
    assert!((dp.energy_j - best).abs() < 1e-12 * best, "DP {} vs brute force {best}", dp.energy_j);
}

#[test]
fn the_ga_is_reproducible_from_its_seed() {
    let (_s, _robot, _dynamics, model, settings) = singular_support::example2();
    let mut ga = settings.ga;
    ga.generations = 40;
    let a = genetic(&model, &ga);
    let b = genetic(&model, &ga);
    assert_eq!(a, b);
    ga.seed += 1;
    let c = genetic(&model, &ga);
    assert_ne!(a.genome, c.genome);
}

#[test]
fn the_fitted_trajectories_of_all_three_methods_meet_every_tolerance() {
    let (s, robot, _dynamics, model, settings) = singular_support::example2();
    let planner = orbitrig::plan::Planner::new(&robot, &s.motion, s.t_p_s, s.tolerances, s.planner);
    let mut ga_settings = settings.ga;
    ga_settings.generations = 100;
    let profiles = [
        global_optimum(&model, settings.sigma_range, &settings.dp_levels).unwrap().optimum.u_rad_s,
        linear_sweep(&model, settings.lambda_cap, settings.lambda_step).unwrap().u_rad_s,
        genetic(&model, &ga_settings).u_rad_s,
    ];
    for u in &profiles {
        let d = model.decouple(u).unwrap();
        let r = orbitrig::plan::singular::fit::fitted_report(&planner, &model, &d, "test").unwrap();
        assert!(r.violations.is_empty(), "{:?}", r.violations);
        // The spline interpolates the nodes: at the sample times q4 + q6 is Q.
        let tr = &r.candidate.trajectory;
        let step = (tr.t_s.len() - 1) as f64 / (model.n_samples() - 1) as f64;
        for k in 0..model.n_samples() {
            let i = (k as f64 * step).round() as usize;
            if (tr.t_s[i] - model.stretch.t_s[k]).abs() < 1e-12 {
                assert!((tr.q_rad[i][3] + tr.q_rad[i][5] - model.stretch.q_comb_rad[k]).abs() < 1e-9);
            }
        }
        // The fitted energy is the F_D model's within the spline's deviation from the
        // piecewise-constant-acceleration profile (0.1 %).
        assert!((r.energy_j - d.energy_j).abs() < 1e-3 * d.energy_j, "{} vs {}", r.energy_j, d.energy_j);
    }
}

/// The whole singular plan is the same on one thread as on several: the GA scores on the
/// planner's threads (one: everything on the caller's), methods 1 and 2 beside it.
#[test]
fn the_singular_plan_is_the_same_for_any_thread_count() {
    let (s, robot, _dynamics, _model, mut settings) = singular_support::example2();
    settings.ga.generations = 60;
    let plan = |threads: usize| {
        let mut planner = orbitrig::plan::Planner::new(&robot, &s.motion, s.t_p_s, s.tolerances, s.planner);
        planner.threads = threads;
        orbitrig::plan::singular::outcome::plan_whole_motion(&planner, s.planner.n_dis_start, &settings)
            .unwrap()
            .expect("example 2 is wrist-singular throughout")
    };
    let one = plan(1);
    assert_eq!(one.summary.decoupling.len(), 3, "{:?}", one.summary.decoupling);
    for threads in [2, 3] {
        assert_eq!(plan(threads), one, "{threads} threads");
    }
}
