//! The planner on the paper's Example 1: optimality against brute force and against
//! Dijkstra on the real graph, nodes that are IK solutions with exact rates, rejection of
//! jumps between branches and full turns, and every constraint of Eq. 9 on the result.

use std::path::Path;

use orbitrig::config::robot::load_robot;
use orbitrig::config::scenario::{Scenario, load_scenario};
use orbitrig::model::Robot;
use orbitrig::plan::edges::{EdgeJudge, EdgeRejection};
use orbitrig::plan::{Planner, Tolerances};

fn example1() -> (Scenario, Robot) {
    let s = load_scenario(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/config/scenarios/example1.toml")))
        .unwrap();
    let r = load_robot(&s.robot_file).unwrap();
    (s, r)
}

fn planner<'a>(s: &'a Scenario, r: &'a Robot) -> Planner<'a> {
    Planner::new(r, &s.motion, s.t_p_s, s.tolerances, s.planner)
}

#[test]
fn optimum_equals_brute_force_over_every_node_sequence() {
    let (mut s, r) = example1();
    // A short stretch at a coarse grid keeps the enumeration small: 5 layers.
    s.t_p_s = 4.0;
    let p = planner(&s, &r);
    let space = p.solution_space(5).unwrap();
    let graph = p.graph(&space);
    let best = graph.energy.shortest_path().unwrap();
    let sizes: Vec<usize> = space.layers.iter().map(|l| l.nodes.len()).collect();
    let total: usize = sizes.iter().product();
    assert!(total > 10_000, "a real search space ({total} sequences)");
    let (mut brute, mut idx) = (f64::INFINITY, vec![0usize; sizes.len()]);
    'all: loop {
        brute = brute.min(graph.energy.path_cost(&idx));
        for k in 0..sizes.len() {
            idx[k] += 1;
            if idx[k] < sizes[k] {
                continue 'all;
            }
            idx[k] = 0;
        }
        break;
    }
    assert!(brute.is_finite());
    assert!((best.cost - brute).abs() <= 1e-9 * brute, "DP {} vs brute force {brute}", best.cost);
}

#[test]
fn dp_and_dijkstra_agree_on_the_example_graph() {
    let (s, r) = example1();
    let p = planner(&s, &r);
    let space = p.solution_space(100).unwrap();
    let graph = p.graph(&space);
    let dp = graph.energy.shortest_path().unwrap();
    let dj = graph.energy.dijkstra().unwrap();
    assert!((dp.cost - dj.cost).abs() <= 1e-9 * dp.cost);
    let dp = graph.displacement.shortest_path().unwrap();
    let dj = graph.displacement.dijkstra().unwrap();
    assert!((dp.cost - dj.cost).abs() <= 1e-9 * dp.cost);
}

#[test]
fn nodes_are_ik_solutions_with_the_flange_twist() {
    let (s, r) = example1();
    let p = planner(&s, &r);
    let space = p.solution_space(40).unwrap();
    for layer in &space.layers {
        let f = &layer.flange;
        for n in &layer.nodes {
            let pose = r.fk(&n.q);
            assert!((pose.translation.vector - f.pose.translation.vector).norm() < 1e-9);
            assert!((pose.rotation.matrix() - f.pose.rotation.matrix()).amax() < 1e-9);
            let twist = r.jacobian(&n.q) * n.qd;
            let want = [
                f.velocity_m_s.x,
                f.velocity_m_s.y,
                f.velocity_m_s.z,
                f.omega_rad_s.x,
                f.omega_rad_s.y,
                f.omega_rad_s.z,
            ];
            for k in 0..6 {
                assert!((twist[k] - want[k]).abs() < 1e-9, "twist {k}");
            }
            assert!(r.limits.contains(&n.q, 0.0));
        }
    }
}

#[test]
fn jumps_between_branches_and_full_turns_are_rejected() {
    let (s, r) = example1();
    let p = planner(&s, &r);
    // Coarse: Δt = 6.7 s, so a full turn of a wrist joint stays under its speed limit and
    // only the path-tracking check can tell the jump from a real motion.
    let space = p.solution_space(10).unwrap();
    let (la, lb) = (&space.layers[1], &space.layers[2]);
    let judge =
        EdgeJudge::new(&r, &p.dynamics, &s.motion, &s.tolerances, &s.planner, la.t_s, lb.t_s - la.t_s);
    let (mut continuations, mut branch_jumps, mut turn_jumps) = (0, 0, 0);
    for a in &la.nodes {
        for b in &lb.nodes {
            let verdict = judge.judge(a, b);
            if a.branch == b.branch && a.turns == b.turns {
                assert!(verdict.is_ok(), "continuation {} rejected: {verdict:?}", a.branch);
                continuations += 1;
            } else if a.branch.shoulder != b.branch.shoulder || a.branch.elbow != b.branch.elbow {
                assert!(verdict.is_err(), "arm branch jump {} -> {} accepted", a.branch, b.branch);
                branch_jumps += 1;
            } else if a.branch == b.branch {
                assert_eq!(
                    verdict,
                    Err(EdgeRejection::LeavesPath),
                    "turn jump {:?} -> {:?}",
                    a.turns,
                    b.turns
                );
                turn_jumps += 1;
            }
        }
    }
    assert!(
        continuations > 0 && branch_jumps > 0 && turn_jumps > 0,
        "{continuations} {branch_jumps} {turn_jumps}"
    );
}

#[test]
fn example1_meets_every_constraint_of_eq9() {
    let (s, r) = example1();
    let outcome = planner(&s, &r).plan().unwrap();
    let plan = &outcome.plan;
    assert!(outcome.ok(), "violations: {:?}", plan.verification.violations);
    // The N_dis search grew from N_d0 until the tolerances held, and stopped there.
    assert_eq!(outcome.sweep.first().unwrap().0, s.planner.n_dis_start);
    assert!(outcome.sweep.last().unwrap().1.as_ref().is_ok_and(|v| v.ok()));
    let tr = &plan.optimal().trajectory;
    assert_eq!(tr.t_s.len(), s.planner.n_traj);
    let l = &r.limits;
    for k in 0..tr.t_s.len() {
        for i in 0..6 {
            assert!(tr.q_rad[k][i] >= l.q_min_rad[i] && tr.q_rad[k][i] <= l.q_max_rad[i]);
            assert!(tr.qd_rad_s[k][i].abs() <= l.qd_max_rad_s[i]);
            assert!(tr.qdd_rad_s2[k][i].abs() <= l.qdd_max_rad_s2[i]);
        }
    }
    let Tolerances { gamma_v_m_s, gamma_omega_rad_s, gamma_m_force_n, gamma_m_torque_nm } = s.tolerances;
    let e = &plan.verification.errors;
    assert!(e.centroid_velocity_m_s.worst() <= gamma_v_m_s);
    assert!(e.omega_body_rad_s.worst() <= gamma_omega_rad_s);
    assert!(e.force_n.worst() <= gamma_m_force_n);
    assert!(e.torque_nm.worst() <= gamma_m_torque_nm);
    // The energy is the trapezoid of the sampled power, which is Σ|τ q̇|.
    let power: Vec<f64> =
        (0..tr.t_s.len()).map(|k| tr.tau_nm[k].component_mul(&tr.qd_rad_s[k]).abs().sum()).collect();
    let energy: f64 =
        (1..tr.t_s.len()).map(|k| 0.5 * (tr.t_s[k] - tr.t_s[k - 1]) * (power[k] + power[k - 1])).sum();
    assert!((energy - tr.energy_j).abs() <= 1e-9 * energy);
    // π_SL is on the same graph and never cheaper in graph energy than the optimum.
    assert!(
        plan.graph.energy.path_cost(&plan.baseline_sl.path.nodes) >= plan.alternatives[0].path.cost - 1e-9
    );
    // Here π_SL runs through π_Opt's nodes, so the planner takes π_Opt's fit for it: the
    // same as fitting π_SL afresh, and π_SL keeps its own (displacement) cost.
    let sl = &plan.baseline_sl;
    assert_eq!(sl.path.nodes, plan.optimal().path.nodes);
    assert_eq!(planner(&s, &r).candidate(&plan.space, sl.path.clone()).unwrap(), *sl);
    assert!((sl.path.cost - plan.graph.displacement.path_cost(&sl.path.nodes)).abs() <= 1e-12 * sl.path.cost);
}

#[test]
fn planning_is_deterministic() {
    let (s, r) = example1();
    let a = planner(&s, &r).plan_fixed(50).unwrap();
    let b = planner(&s, &r).plan_fixed(50).unwrap();
    assert_eq!(a, b);
}

#[test]
fn a_disconnected_graph_names_the_layer_and_what_cut_it() {
    let (mut s, r) = example1();
    // At N_dis = 20 the Hermite steps miss the nutation by about a degree; an edge
    // tolerance of 1·γ·Δt cuts every edge.
    s.planner.edge_tolerance_factor = 1.0;
    let err = planner(&s, &r).plan_at(20).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, orbitrig::plan::PlanError::Disconnected { n_dis: 20, .. }), "{msg}");
    assert!(msg.contains("layer ") && msg.contains("t = "), "{msg}");
    assert!(msg.contains("leaves the given path"), "{msg}");
}

#[test]
fn an_unreachable_pose_names_the_time_and_the_pose() {
    let (s, mut r) = example1();
    // Shrink A3's range so the example's arm pose leaves it part-way through.
    r.limits.q_max_rad[2] = 2.0f64.to_radians();
    let err = planner(&s, &r).plan_at(30).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("t = ") && msg.contains(") m has no joint solution"), "{msg}");
}
