//! The servo step allocates nothing: the binary's counting global allocator (this test's
//! thread only) sees zero allocations or frees over a whole run — a
//! fault and its reset, idle, approach, replay, a stale bridge, the jerk-limited stop,
//! holding, the re-sync, a resume, rejected states (NaN, backwards), a bridge disabled
//! mid-motion and re-enabled, an invalid F/T reading, several states drained in one cycle,
//! the round-trip histogram and what the status reads of the servo, and the event queue.
use crate::servo_support;

use crate::counting;
use servo_support::servo::loaded_servo;

use orbitrig::config::robot::load_robot;
use orbitrig::runtime::servo::{ServoCommand, Tick};
use orbitrig_ipc::{ServoMode, Setpoint, State, state_flags};

#[test]
fn servo_step_does_not_allocate() {
    let robot = load_robot(std::path::Path::new("config/robots/kr60.toml")).unwrap();
    let l = robot.limits;
    let (mut servo, mid) = loaded_servo(&robot, 1e-9); // trips every cycle: the alarm path must not allocate either
    let mut st = State::zeroed();
    // Just beyond joint 1's range (a plausible measurement): the first hold setpoint
    // breaks the limit and the servo faults until reset.
    st.q_rad = core::array::from_fn(|i| mid[i] + 0.3);
    let inside = st.q_rad;
    st.q_rad[0] = l.q_max_rad[0] + 0.05;
    st.status_flags = state_flags::ENABLED | state_flags::FT_VALID;
    let mut sp = Setpoint::zeroed();
    let mut modes_seen = [false; 7];
    let mut status_sum = 0u64;

    let before = counting::events();
    for k in 0..14_000u64 {
        match k {
            5 => st.q_rad = inside,
            6 => servo.command(ServoCommand::Reset).unwrap(),
            10 => servo.command(ServoCommand::Start).unwrap(),
            5010 => servo.command(ServoCommand::Resume).unwrap(),
            // Drives off mid-motion, back on, resumed.
            5600 => st.status_flags = state_flags::FT_VALID,
            5800 => st.status_flags = state_flags::ENABLED | state_flags::FT_VALID,
            5810 => servo.command(ServoCommand::Resume).unwrap(),
            // No valid F/T reading for a while.
            6500 => st.status_flags = state_flags::ENABLED,
            6600 => st.status_flags = state_flags::ENABLED | state_flags::FT_VALID,
            _ => {}
        }
        // The bridge goes silent at cycle 2000 (mid-motion): stale → stop → holding; back
        // at 5000: re-sync, then resume.
        let fresh = !(2000..5000).contains(&k);
        if fresh {
            st.sequence += 1;
        }
        let mut bad = st;
        let sent_state = match k {
            6000..6003 => {
                bad.q_rad[2] = f64::NAN;
                &bad
            }
            6100 => {
                bad.sequence -= 3;
                &bad
            }
            _ => &st,
        };
        // Several states in one cycle: a bad one, then the good one.
        let mut drained = [*sent_state; 2];
        drained[0].q_rad[1] = f64::INFINITY;
        let states = if k == 6700 { &drained[..] } else { core::slice::from_ref(sent_state) };
        // Now and then an overrun: the deadlines skipped are caught up (and beyond 20 ms slipped).
        let skipped = match k % 997 {
            0 => 3,
            500 => 40,
            _ => 0,
        };
        let tick = Tick { deadline_ns: k * 1_000_000, now_ns: k * 1_000_000 + 250_000, skipped };
        if servo.step(tick, states, &mut sp) {
            st.q_rad = sp.q_rad;
            st.qd_rad_s = sp.qd_rad_s;
            st.last_setpoint_sequence = sp.sequence;
        }
        while servo.pop_event().is_some() {}
        modes_seen[servo.mode() as usize] = true;
        // What the daemon's status reads of the servo.
        let (link, age_ns) = servo.bridge_link(k * 1_000_000);
        let rt = servo.round_trip();
        status_sum = status_sum
            .wrapping_add(u64::from(link) + age_ns % 7)
            .wrapping_add(rt.value_at_quantile(0.5) + rt.value_at_quantile(0.99) + rt.max())
            .wrapping_add(servo.bridge().flags.into());
    }
    let after = counting::events();
    assert_eq!(after - before, 0, "allocations or frees during the servo run");
    assert!(status_sum > 0);
    let c = servo.counters();
    assert!(c.caught_up_periods > 0 && c.slipped_periods > 0, "overruns were exercised: {c:?}");
    assert_eq!(c.rejected_states, 5);
    assert_eq!(c.bridge_disabled_stops, 1, "the disable came mid-motion");
    assert!(c.ft_suspended_cycles > 0 && c.ft_suspended_cycles <= 100, "{}", c.ft_suspended_cycles);
    assert!(servo.round_trip().len() > 5000, "round trips recorded: {}", servo.round_trip().len());
    assert_eq!(servo.mode(), ServoMode::Holding);
    for m in [
        ServoMode::Fault,
        ServoMode::Approaching,
        ServoMode::Replaying,
        ServoMode::Stopping,
        ServoMode::Holding,
    ] {
        assert!(modes_seen[m as usize], "{m:?} not exercised");
    }
}
