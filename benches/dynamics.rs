//! criterion benches (dynamics): RNEA with the SITS, the F/T sensor reading from a joint
//! state, both from one pass against the two separate calls, and the mechanical energy. Run: `cargo bench --bench dynamics`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use orbitrig::config::robot::load_robot;
use orbitrig::model::JointVector;
use orbitrig::model::dynamics::{Dynamics, mechanical_energy};

fn benches(c: &mut Criterion) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/robots/kr60.toml");
    let robot = load_robot(&file).unwrap_or_else(|e| panic!("{e}"));
    let dynamics = Dynamics::new(&robot);
    let q = JointVector::new(0.3, -0.8, 0.5, 1.1, -0.7, 0.4);
    let qd = JointVector::new(0.5, -0.4, 0.6, 1.2, -0.9, 1.5);
    let qdd = JointVector::new(1.0, 0.8, -1.2, 2.0, 1.5, -2.5);

    c.bench_function("rnea_with_payload_and_friction", |b| {
        b.iter(|| dynamics.inverse_dynamics(black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    c.bench_function("rnea_gravity_only", |b| b.iter(|| dynamics.gravity_torques(black_box(&q))));
    c.bench_function("ft_wrench_from_joints", |b| {
        b.iter(|| dynamics.wrench_from_joints(black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    c.bench_function("torques_and_wrench_one_pass", |b| {
        b.iter(|| dynamics.torques_and_wrench(black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    c.bench_function("rnea_then_ft_wrench_two_passes", |b| {
        b.iter(|| {
            let tau = dynamics.inverse_dynamics(black_box(&q), black_box(&qd), black_box(&qdd));
            (tau, dynamics.wrench_from_joints(black_box(&q), black_box(&qd), black_box(&qdd)))
        })
    });
    c.bench_function("dynamics_new", |b| b.iter(|| Dynamics::new(black_box(&robot))));
    c.bench_function("mechanical_energy", |b| {
        b.iter(|| mechanical_energy(black_box(&robot), black_box(&q), black_box(&qd)))
    });
}

criterion_group!(dynamics_benches, benches);
criterion_main!(dynamics_benches);
