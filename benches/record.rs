//! Cost of the per-cycle record on the servo thread (`cargo bench --bench record`): building
//! a [`CycleRecord`] from the servo and the bridge state (with the planned-wrench lookup of
//! a replay setpoint), and one push into the lock-free ring (popped at once by the same
//! thread, so the ring never fills; the writer's share is not on the servo thread).

#[path = "../tests/servo_support/sine.rs"]
#[allow(dead_code)] // shared with the tests, which read fields this bench does not
mod sine;

use sine::{SinePlan, sine_plan};

use criterion::{Criterion, criterion_group, criterion_main};
use orbitrig::config::robot::load_robot;
use orbitrig::motion::limits::SetpointLimits;
use orbitrig::runtime::config::{MonitorConfig, Reaction};
use orbitrig::runtime::record::{CycleClock, CycleRecord, RecordRing};
use orbitrig::runtime::servo::{Servo, ServoCommand, ServoSettings, Tick};
use orbitrig_ipc::{ServoMode, Setpoint, State, state_flags};

/// A servo replaying a 2 s sine plan of 1001 samples, and a state that reports the newest
/// replay setpoint applied.
fn replaying() -> (Servo, State, Setpoint) {
    let robot = load_robot(std::path::Path::new("config/robots/kr60.toml")).unwrap();
    let l = robot.limits;
    let SinePlan { plan, start_rad, .. } = sine_plan(&robot, 1001);
    let monitors = MonitorConfig {
        ft_reaction: Reaction::Warn,
        ft_cycles: 1,
        ft_allowance_force_n: 0.0,
        ft_allowance_torque_nm: 0.0,
        tracking_max_rad: 1.0,
        tracking_reaction: Reaction::Warn,
        tracking_lag_cycles: 0,
        stale_cycles: 1000,
        stale_reaction: Reaction::Stop,
    };
    let settings = ServoSettings {
        period_s: 1e-3,
        approach_scale: 1.0,
        stop_scale: 1.0,
        limits: SetpointLimits::new(l, 0.01, 1e-3),
        monitors,
    };
    let mut servo = Servo::new(settings).unwrap();
    servo.command(ServoCommand::Load(Box::new(plan))).unwrap();
    let mut st = State::zeroed();
    st.q_rad = start_rad;
    st.status_flags = state_flags::ENABLED | state_flags::FT_VALID;
    let mut sp = Setpoint::zeroed();
    for k in 0..2000u64 {
        if k == 1 {
            servo.command(ServoCommand::Start).unwrap();
        }
        st.sequence += 1;
        if servo.step(Tick::on_time(k * 1_000_000), core::slice::from_ref(&st), &mut sp) {
            st.q_rad = sp.q_rad;
            st.last_setpoint_sequence = sp.sequence;
        }
        if servo.mode() == ServoMode::Replaying && k > 500 {
            break;
        }
    }
    assert_eq!(servo.mode(), ServoMode::Replaying);
    (servo, st, sp)
}

fn bench(c: &mut Criterion) {
    let (servo, st, sp) = replaying();
    let clock =
        CycleClock { cycle: 1, wake_ns: 1, lateness_ns: 30_000, period_ns: 1_000_000, missed_total: 0 };
    assert!(CycleRecord::capture(clock, &servo, Some(&st), &sp, true).ft_compared);
    let ring = RecordRing::new(4096);
    c.bench_function("record capture (replaying, planned-wrench lookup)", |b| {
        b.iter(|| CycleRecord::capture(clock, std::hint::black_box(&servo), Some(&st), &sp, true))
    });
    let r = CycleRecord::capture(clock, &servo, Some(&st), &sp, true);
    c.bench_function("record ring push + pop", |b| {
        b.iter(|| {
            ring.push(std::hint::black_box(r));
            ring.pop()
        })
    });
    c.bench_function("record capture + push + pop", |b| {
        b.iter(|| {
            ring.push(CycleRecord::capture(clock, std::hint::black_box(&servo), Some(&st), &sp, true));
            ring.pop()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
