//! Faults with the mock clock: stale and frozen bridges stop within `stale_cycles`
//! cycles and resume on command with the plan's timing; every kind of bad state is
//! rejected, counted and changes nothing the servo does; reset leaves fault.

use orbitrig_ipc::{ServoMode, State};

use super::validate::{POSITION_MARGIN_RAD, Rejection, VELOCITY_FACTOR};
use super::{CommandError, Servo, ServoCommand, ServoEvent};
use crate::runtime::config::Reaction;
use crate::runtime::monitors::Alarm;
use crate::runtime::servo_tests::{
    DT, Robot1, Run, check_stream, drive, drive_with, monitors, q0, robot, settings, sine_plan,
};

fn servo_with_stale(stale_cycles: u32, ft: Reaction) -> (Servo, Robot1, Run) {
    let robot = robot();
    let mut m = monitors(ft, Reaction::Stop);
    m.stale_cycles = stale_cycles;
    let mut servo = Servo::new(settings(&robot, m)).unwrap();
    servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))).unwrap();
    let bot = Robot1::new(&robot, q0(&robot));
    (servo, bot, Run::new())
}

/// Replays `cycles` cycles of a healthy bridge after the start.
fn replaying(stale_cycles: u32, cycles: usize) -> (Servo, Robot1, Run) {
    let (mut servo, mut bot, mut run) = servo_with_stale(stale_cycles, Reaction::Warn);
    drive(&mut servo, &mut bot, 2, None, &mut run);
    servo.command(ServoCommand::Start).unwrap();
    drive(&mut servo, &mut bot, cycles, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Replaying);
    (servo, bot, run)
}

/// The servo cycle (1-based, like `Servo::cycle`) of the first step that ended in `mode`
/// at or after cycle `from`.
fn first_cycle_in(run: &Run, mode: ServoMode, from: usize) -> usize {
    from + run.modes[from - 1..].iter().position(|&m| m == mode).expect("mode reached")
}

/// A silent bridge (states lost, robot alive) and a frozen one (same state again and
/// again): the stop begins exactly `stale_cycles` = 3 cycles after the last new state,
/// counted independently from the run and from the servo's stamps.
#[test]
fn silent_and_frozen_bridges_stop_three_cycles_after_the_last_state() {
    for frozen in [false, true] {
        let (mut servo, mut bot, mut run) = replaying(3, 2500);
        // The cycle of the last step with a new state: the frozen state itself is new
        // once (the robot produced it after the last setpoint), then repeats.
        let last_fresh = run.modes.len() + usize::from(frozen);
        let frozen_state = bot.state;
        drive_with(&mut servo, &mut bot, 2000, &mut run, |_, _| frozen.then_some(frozen_state));
        let stop = first_cycle_in(&run, ServoMode::Stopping, last_fresh + 1);
        assert_eq!(stop - last_fresh, 3, "frozen {frozen}");
        let fc = servo.counters().fault_cycles;
        assert_eq!((fc.stale_last_state, fc.stale_alarm), (last_fresh as u64, stop as u64));
        assert_eq!(servo.mode(), ServoMode::Holding);
        assert_eq!(servo.counters().rejected_states, 0, "a repeat is no news, not an error");
        check_stream(&robot(), &run.sent);
    }
}

/// Stale mid-replay → stop → the bridge comes back → resume: the re-approach is
/// jerk-limited from the measured state, and the replay continues from the plan time
/// where the stop began with the plan's own timing, to the plan's end.
#[test]
fn a_stale_stop_resumes_where_it_began_with_the_plan_timing() {
    let (mut servo, mut bot, mut run) = replaying(3, 2500);
    drive(&mut servo, &mut bot, 1500, Some(0), &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    let stop_cycle = servo.counters().fault_cycles.stale_alarm as usize;
    let t_stop = run.plan_t[run.sent.iter().position(|s| s.mode == ServoMode::Stopping as u32).unwrap()];
    let t_resume = servo.resume_time_s().expect("a monitor's stop is resumable");
    // The stop began in the cycle after the last replayed one: that cycle's plan time.
    assert!((t_resume - t_stop).abs() < 1e-12 && stop_cycle > 0);
    assert_eq!(servo.command(ServoCommand::Resume), Err(CommandError::BridgeStale));
    let held = run.sent.len();
    drive(&mut servo, &mut bot, 5, None, &mut run);
    assert!(run.events.contains(&ServoEvent::Resynced));
    assert_eq!(run.sent[held].q_rad, bot_position_before(&run, held), "re-synced to the measured state");
    servo.command(ServoCommand::Resume).unwrap();
    drive(&mut servo, &mut bot, 9000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert!(run.events.contains(&ServoEvent::PlanFinished { id: 7 }));
    let mut plan = sine_plan(&robot(), 1.0);
    let resumed: Vec<usize> =
        (held..run.sent.len()).filter(|&i| run.sent[i].mode == ServoMode::Replaying as u32).collect();
    let t0 = run.plan_t[resumed[0]];
    assert!((0.0..=DT).contains(&(t0 - t_resume)), "replay re-entered at {t0}, stop began at {t_resume}");
    for (k, &i) in resumed.iter().enumerate() {
        let t = run.plan_t[i];
        assert!((t - (t0 + k as f64 * DT)).abs() < 1e-9, "plan timing");
        let want = plan.track.sample(t);
        assert!((0..6).all(|j| (run.sent[i].q_rad[j] - want.q_rad[j]).abs() < 1e-12));
    }
    // Inside every limit before the silence and after the re-sync (the re-sync itself is
    // a jump to where the robot is, by construction of a held robot: none here).
    check_stream(&robot(), &run.sent[..held]);
    check_stream(&robot(), &run.sent[held..]);
}

/// Where the in-process robot was when setpoint `i` was computed: the one LAG back.
fn bot_position_before(run: &Run, i: usize) -> [f64; 6] {
    run.sent[i - 1 - crate::runtime::servo_tests::LAG].q_rad
}

#[test]
fn an_operator_stop_is_final_a_monitor_stop_is_not() {
    let (mut servo, mut bot, mut run) = replaying(20, 2500);
    servo.command(ServoCommand::Stop).unwrap();
    drive(&mut servo, &mut bot, 1500, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert_eq!(servo.resume_time_s(), None);
    assert_eq!(servo.command(ServoCommand::Resume), Err(CommandError::NothingToResume));
    // A pause, turned into a stop by a monitor, stays resumable at the pause's plan time.
    servo.command(ServoCommand::Start).unwrap();
    drive(&mut servo, &mut bot, 3000, None, &mut run);
    servo.command(ServoCommand::Pause).unwrap();
    let paused_at = servo.resume_time_s();
    assert!(paused_at.is_some());
    drive(&mut servo, &mut bot, 30, Some(0), &mut run);
    assert_eq!(servo.mode(), ServoMode::Stopping, "the stale monitor's stop took over the pause");
    assert_eq!(servo.resume_time_s(), paused_at);
    // An operator stop of a resumable hold ends it.
    drive(&mut servo, &mut bot, 2000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    servo.command(ServoCommand::Stop).unwrap();
    assert_eq!(servo.command(ServoCommand::Resume), Err(CommandError::NothingToResume));
}

/// Resume starts the generator from the measured state, not the held setpoint: a robot
/// standing 0.03 rad off its hold (inside the tracking bound) is re-approached from where
/// it is, so the first approach setpoint is one cycle of rest-to-motion from it.
#[test]
fn resume_starts_from_the_measured_state() {
    let (mut servo, mut bot, mut run) = replaying(20, 2500);
    servo.command(ServoCommand::Pause).unwrap();
    drive(&mut servo, &mut bot, 2000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    bot.q_offset_rad = 0.03;
    // The next state shows the offset once the robot applies a hold setpoint.
    drive(&mut servo, &mut bot, 5, None, &mut run);
    let measured = bot.state.q_rad;
    let held = run.sent.last().unwrap().q_rad;
    assert!((measured[0] - held[0] - 0.03).abs() < 1e-12);
    servo.command(ServoCommand::Resume).unwrap();
    let from = run.sent.len();
    drive(&mut servo, &mut bot, 4000, None, &mut run);
    let first = run.sent[from];
    assert_eq!(first.mode, ServoMode::Approaching as u32);
    let l = robot().limits;
    for j in 0..6 {
        // From rest, one cycle of jerk j_max moves at most j_max·dt³/6.
        let reach = l.qddd_max_rad_s3[j] * DT.powi(3) / 6.0 + 1e-12;
        assert!((first.q_rad[j] - measured[j]).abs() <= reach, "joint {j}");
    }
    assert_eq!(servo.counters().monitors.tracking_excursions, 0);
    check_stream(&robot(), &run.sent[from..]);
}

/// F/T beyond γ_M for `ft_cycles` = 3 consecutive states: the reaction (pause) comes in
/// the third cycle, that cycle's setpoint already decelerating; the stamps agree.
#[test]
fn ft_reaction_comes_in_the_cycle_of_the_third_excursive_state() {
    let (mut servo, mut bot, mut run) = servo_with_stale(20, Reaction::Pause);
    drive(&mut servo, &mut bot, 2, None, &mut run);
    servo.command(ServoCommand::Start).unwrap();
    drive(&mut servo, &mut bot, 3000, None, &mut run);
    bot.ft_offset_n = 5.0;
    let before = run.modes.len();
    drive(&mut servo, &mut bot, 500, None, &mut run);
    let fc = servo.counters().fault_cycles;
    // The state read in cycle before + 1 was measured before the offset; the one read in
    // before + 2 is the first with it.
    assert_eq!(fc.ft_first_excursion, before as u64 + 2);
    assert_eq!(fc.ft_reaction - fc.ft_first_excursion, 2);
    assert_eq!(first_cycle_in(&run, ServoMode::Pausing, before + 1) as u64, fc.ft_reaction);
}

/// A way to spoil a good state.
type Spoil = Box<dyn Fn(&mut State)>;

fn bad_states(robot: &crate::model::robot::Robot) -> Vec<(&'static str, Spoil)> {
    let l = robot.limits;
    let q_max0 = l.q_max_rad[0];
    let qd_max1 = l.qd_max_rad_s[1];
    vec![
        ("q NaN", Box::new(|s: &mut State| s.q_rad[2] = f64::NAN)),
        ("q +inf", Box::new(|s: &mut State| s.q_rad[0] = f64::INFINITY)),
        ("qd NaN", Box::new(|s: &mut State| s.qd_rad_s[5] = f64::NAN)),
        ("tau -inf", Box::new(|s: &mut State| s.tau_nm[1] = f64::NEG_INFINITY)),
        ("wrench NaN", Box::new(|s: &mut State| s.wrench_sensor[4] = f64::NAN)),
        ("q beyond margin", Box::new(move |s: &mut State| s.q_rad[0] = q_max0 + POSITION_MARGIN_RAD * 1.01)),
        ("qd absurd", Box::new(move |s: &mut State| s.qd_rad_s[1] = -VELOCITY_FACTOR * qd_max1 * 1.01)),
        ("foreign ABI", Box::new(|s: &mut State| s.abi_version = orbitrig_ipc::ABI_VERSION + 1)),
        ("backwards", Box::new(|s: &mut State| s.sequence -= 5)),
    ]
}

/// Each kind of bad state mid-replay is rejected and counted, and the servo does exactly
/// what it does when no state arrives in that cycle: same setpoints, same modes.
#[test]
fn every_kind_of_bad_state_is_rejected_counted_and_changes_nothing() {
    let robot = robot();
    for (name, spoil) in bad_states(&robot) {
        let (mut a, mut bot_a, mut run_a) = replaying(20, 2000);
        let (mut b, mut bot_b, mut run_b) = replaying(20, 2000);
        let bad: [usize; 3] = [3, 4, 9];
        drive_with(&mut a, &mut bot_a, 40, &mut run_a, |k, mut s| {
            if bad.contains(&k) {
                spoil(&mut s);
            }
            Some(s)
        });
        drive_with(&mut b, &mut bot_b, 40, &mut run_b, |k, s| (!bad.contains(&k)).then_some(s));
        assert_eq!(a.counters().rejected_states, 3, "{name}");
        assert_eq!(run_a.sent, run_b.sent, "{name}: a rejected state changed a setpoint");
        assert_eq!(run_a.modes, run_b.modes, "{name}");
        let rejected: Vec<&ServoEvent> =
            run_a.events.iter().filter(|e| matches!(e, ServoEvent::StateRejected(_))).collect();
        assert_eq!(rejected.len(), 2, "{name}: one event per run of rejections: {rejected:?}");
        let mut b_counters = b.counters();
        b_counters.rejected_states = 3;
        assert_eq!(a.counters(), b_counters, "{name}: only the rejection count differs");
    }
}

/// The bounds: just inside the margin (a robot braking past its software limit) is a
/// measurement, just outside is not.
#[test]
fn position_and_velocity_bounds_are_the_margin_and_the_factor() {
    let robot = robot();
    let l = robot.limits;
    let check = super::validate::StateCheck::new(&l);
    let mut st = State::zeroed();
    st.q_rad = q0(&robot);
    st.q_rad[3] = l.q_min_rad[3] - 0.99 * POSITION_MARGIN_RAD;
    st.qd_rad_s[4] = 0.99 * VELOCITY_FACTOR * l.qd_max_rad_s[4];
    assert_eq!(check.check(&st), Ok(()));
    st.q_rad[3] = l.q_min_rad[3] - 1.01 * POSITION_MARGIN_RAD;
    assert!(matches!(check.check(&st), Err(Rejection::Position { joint: 3, .. })));
    st.q_rad[3] = l.q_min_rad[3];
    st.qd_rad_s[4] = 1.01 * VELOCITY_FACTOR * l.qd_max_rad_s[4];
    assert!(matches!(check.check(&st), Err(Rejection::Velocity { joint: 4, .. })));
}

/// Only bad states (NaN) from mid-replay on: the stale monitor sees silence, the stop
/// begins 3 cycles after the last good state, nothing re-syncs to garbage.
#[test]
fn only_bad_states_stop_the_robot_like_silence() {
    let (mut servo, mut bot, mut run) = replaying(3, 2500);
    let last_good = run.modes.len();
    drive_with(&mut servo, &mut bot, 2000, &mut run, |_, mut s| {
        s.q_rad[0] = f64::NAN;
        Some(s)
    });
    assert_eq!(first_cycle_in(&run, ServoMode::Stopping, last_good + 1) - last_good, 3);
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert_eq!(servo.counters().rejected_states, 2000);
    assert!(!run.events.contains(&ServoEvent::Resynced));
    assert_eq!(servo.command(ServoCommand::Resume), Err(CommandError::BridgeStale));
    check_stream(&robot(), &run.sent);
}

/// A bridge restarted after a silence counts its states from 1 again: accepted as a new
/// session once stale and at rest (then re-synced), rejected while the stop still runs.
#[test]
fn a_restarted_bridge_sequence_is_a_new_session_only_after_a_silence_at_rest() {
    let (mut servo, mut bot, mut run) = replaying(3, 2500);
    drive(&mut servo, &mut bot, 5, Some(0), &mut run);
    assert_eq!(servo.mode(), ServoMode::Stopping);
    let mut restarted = bot.state;
    restarted.sequence = 1;
    drive_with(&mut servo, &mut bot, 1, &mut run, |_, _| Some(restarted));
    assert_eq!(servo.counters().rejected_states, 1, "backwards while stopping");
    drive(&mut servo, &mut bot, 1500, Some(0), &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    let mut seq = 0;
    drive_with(&mut servo, &mut bot, 10, &mut run, |_, mut s| {
        seq += 1;
        s.sequence = seq;
        Some(s)
    });
    assert!(run.events.iter().any(|e| matches!(e, ServoEvent::BridgeRestarted { got: 1, .. })));
    assert!(run.events.contains(&ServoEvent::Resynced));
    assert_eq!(servo.counters().rejected_states, 1);
    servo.command(ServoCommand::Resume).unwrap();
}

/// A measured start just beyond a joint's range (within the plausibility margin) makes
/// the first hold setpoint break the position limit: fault, nothing sent. Reset is refused
/// outside fault and with a stale bridge; once the robot is back inside its range and
/// the bridge fresh, reset holds at the measured position and a start replays the plan.
#[test]
fn reset_leaves_fault_for_holding_at_the_measured_position_only_with_a_fresh_bridge() {
    let robot = robot();
    let (mut servo, _, mut run) = servo_with_stale(3, Reaction::Warn);
    let mut beyond = q0(&robot);
    beyond[0] = robot.limits.q_max_rad[0] + 0.5 * POSITION_MARGIN_RAD;
    let mut bot = Robot1::new(&robot, beyond);
    // In fault nothing is sent, but a live bridge keeps publishing states.
    let talking = |servo: &mut Servo, bot: &mut Robot1, run: &mut Run, n: usize| {
        for _ in 0..n {
            bot.state.sequence += 1;
            drive(servo, bot, 1, None, run);
        }
    };
    talking(&mut servo, &mut bot, &mut run, 5);
    assert_eq!(servo.mode(), ServoMode::Fault);
    assert!(run.sent.is_empty());
    assert_eq!(servo.counters().limit_rejections, 1);
    assert_eq!(servo.command(ServoCommand::Start), Err(CommandError::NotNow(ServoMode::Fault)));
    assert_eq!(servo.command(ServoCommand::Resume), Err(CommandError::NotNow(ServoMode::Fault)));
    // Silent: no reset towards a robot that does not answer.
    drive(&mut servo, &mut bot, 5, Some(0), &mut run);
    assert_eq!(servo.command(ServoCommand::Reset), Err(CommandError::BridgeStale));
    // Moved back inside (by hand, say) and talking again.
    bot.state.q_rad = q0(&robot);
    talking(&mut servo, &mut bot, &mut run, 2);
    assert_eq!(servo.mode(), ServoMode::Fault, "no way out of fault without the command");
    servo.command(ServoCommand::Reset).unwrap();
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert_eq!(servo.command(ServoCommand::Reset), Err(CommandError::NotNow(ServoMode::Holding)));
    drive(&mut servo, &mut bot, 3, None, &mut run);
    assert_eq!(run.sent[0].q_rad, q0(&robot), "the first setpoint after reset = measured");
    servo.command(ServoCommand::Start).unwrap();
    drive(&mut servo, &mut bot, 12_000, None, &mut run);
    assert!(run.events.contains(&ServoEvent::PlanFinished { id: 7 }));
    assert_eq!(servo.counters().limit_rejections, 1);
    assert!(run.events.iter().any(|e| matches!(e, ServoEvent::Alarm { alarm: Alarm::Stale { .. }, .. })));
    check_stream(&robot, &run.sent);
}
