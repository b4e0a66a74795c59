//! The record path of the servo cycle allocates nothing: capturing a [`CycleRecord`] and
//! pushing it into the preallocated ring, including pushes into a full ring (dropped and
//! counted), sees zero allocations or frees under the binary's counting global allocator (this
//! test's thread only).
use crate::servo_support;

use crate::counting;
use servo_support::servo::loaded_servo;

use orbitrig::config::robot::load_robot;
use orbitrig::runtime::record::{CycleClock, CycleRecord, RecordRing};
use orbitrig::runtime::servo::{ServoCommand, Tick};
use orbitrig_ipc::{ServoMode, Setpoint, State, state_flags};

#[test]
fn capture_and_push_do_not_allocate() {
    let robot = load_robot(std::path::Path::new("config/robots/kr60.toml")).unwrap();
    let (mut servo, mid) = loaded_servo(&robot, 1.0);
    // Small, so the run also pushes into a full ring between drains.
    let ring = RecordRing::new(64);
    let mut st = State::zeroed();
    st.q_rad = core::array::from_fn(|i| mid[i] + 0.3);
    st.status_flags = state_flags::ENABLED | state_flags::FT_VALID;
    let mut sp = Setpoint::zeroed();
    // A bridge with a pure delay of two setpoints, as the mock.
    let mut line = [Setpoint::zeroed(); 3];
    let (mut compared, mut stored) = (0u64, 0u64);

    let before = counting::events();
    for k in 0..6000u64 {
        if k == 10 {
            servo.command(ServoCommand::Start).unwrap();
        }
        st.sequence += 1;
        let sent = servo.step(Tick::on_time(k * 1_000_000), core::slice::from_ref(&st), &mut sp);
        let clock = CycleClock {
            cycle: k + 1,
            wake_ns: k * 1_000_000,
            lateness_ns: k % 50,
            period_ns: 1_000_000,
            missed_total: 0,
        };
        let r = CycleRecord::capture(clock, &servo, Some(&st), &sp, sent);
        compared += u64::from(r.ft_compared);
        stored += u64::from(ring.push(r));
        if sent {
            line.rotate_left(1);
            line[2] = sp;
            st.q_rad = line[0].q_rad;
            st.last_setpoint_sequence = line[0].sequence;
        }
        while servo.pop_event().is_some() {}
        // The writer drains now and then, less often than the ring fills.
        if k % 100 == 0 {
            while ring.pop().is_some() {}
        }
    }
    let after = counting::events();
    assert_eq!(after - before, 0, "allocations or frees while recording");
    assert!(compared > 1000, "the F/T comparison path ran ({compared} cycles)");
    assert!(ring.dropped() > 0, "pushes into a full ring were exercised");
    assert_eq!(stored + ring.dropped(), 6000);
    assert_eq!(servo.mode(), ServoMode::Holding, "approach, replay and stop were recorded");
}
