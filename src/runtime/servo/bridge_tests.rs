//! The servo obeys its bridge (mock clock, in-process robot): a robot disabled or faulted
//! mid-motion is held where it stands at once, nothing is sent while it stays so, the plan
//! time stands still, and `Resume` finishes the plan once it is enabled again; every state
//! drained in a cycle is validated; an invalid F/T reading suspends Eq. 9; the round trip.

use orbitrig_ipc::state_flags::{ENABLED, FAULT, FT_VALID};
use orbitrig_ipc::{ServoMode, Setpoint, State, bridge_link};

use super::{CommandError, Servo, ServoCommand, ServoEvent, Tick};
use crate::runtime::config::Reaction;
use crate::runtime::monitors::Alarm;
use crate::runtime::servo_tests::{
    DT, LAG, Robot1, Run, check_stream, drive, drive_with, monitors, q0, robot, settings, sine_plan,
};

fn loaded() -> (Servo, Robot1, Run) {
    let robot = robot();
    let mut servo = Servo::new(settings(&robot, monitors(Reaction::Pause, Reaction::Stop))).unwrap();
    servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))).unwrap();
    (servo, Robot1::new(&robot, q0(&robot)), Run::new())
}

/// Started, then `cycles` cycles of a healthy bridge.
fn started(cycles: usize) -> (Servo, Robot1, Run) {
    let (mut servo, mut bot, mut run) = loaded();
    drive(&mut servo, &mut bot, 2, None, &mut run);
    servo.command(ServoCommand::Start).unwrap();
    drive(&mut servo, &mut bot, cycles, None, &mut run);
    (servo, bot, run)
}

/// `n` cycles of a robot that stands with `flags` while its bridge keeps reporting.
fn standing(servo: &mut Servo, bot: &mut Robot1, n: usize, run: &mut Run) {
    for _ in 0..n {
        bot.state.sequence += 1;
        drive(servo, bot, 1, None, run);
    }
}

fn disabled_events(run: &Run) -> Vec<ServoEvent> {
    run.events.iter().copied().filter(|e| matches!(e, ServoEvent::BridgeDisabled { .. })).collect()
}

/// Drives off mid-replay: the servo holds in the cycle it reads the state, sends nothing
/// while the robot stands, keeps the plan time, refuses to resume; once the robot is
/// enabled again the first setpoint is where it stands, at rest, and `Resume` re-approaches
/// and replays the plan to its end within every limit.
#[test]
fn drives_off_mid_replay_holds_at_once_and_resume_finishes_the_plan() {
    for flags in [FT_VALID, ENABLED | FAULT | FT_VALID] {
        let (mut servo, mut bot, mut run) = started(3000);
        assert_eq!(servo.mode(), ServoMode::Replaying);
        let t_before = servo.plan_time_s();
        let sent_before = run.sent.len();
        bot.stand(flags);
        let stood_q = bot.state.q_rad;
        // A wrench far beyond γ_M while disabled: not compared, not an excursion.
        bot.ft_offset_n = 50.0;
        standing(&mut servo, &mut bot, 1, &mut run);
        assert_eq!(servo.mode(), ServoMode::Holding, "held in the cycle the state was read");
        assert_eq!(run.sent.len(), sent_before, "nothing sent to a disabled robot");
        assert_eq!(servo.counters().bridge_disabled_stops, 1);
        let t_stop = servo.resume_time_s().expect("resumable");
        assert!((t_stop - t_before).abs() < 1e-12, "the plan stood still: {t_stop} vs {t_before}");
        match disabled_events(&run)[..] {
            [
                ServoEvent::BridgeDisabled { flags: f, interrupted: Some(ServoMode::Replaying), resume_t_s },
            ] => {
                assert_eq!((f, resume_t_s), (flags, Some(t_stop)))
            }
            ref e => panic!("{e:?}"),
        }
        standing(&mut servo, &mut bot, 500, &mut run);
        assert_eq!(run.sent.len(), sent_before, "nothing sent while disabled");
        assert_eq!(servo.plan_time_s(), t_before, "the plan is not integrated while the robot stands");
        assert_eq!(disabled_events(&run).len(), 1, "one event per disable");
        let word = if flags & FAULT != 0 { "faulted" } else { "disabled" };
        assert_eq!(servo.command(ServoCommand::Resume), Err(CommandError::BridgeDisabled(word, flags)));
        assert_eq!(servo.command(ServoCommand::Start), Err(CommandError::BridgeDisabled(word, flags)));
        let msg = CommandError::BridgeDisabled(word, flags).to_string();
        assert!(msg.contains(word) && msg.contains("once it is enabled"), "{msg}");
        let c = servo.counters();
        assert_eq!(
            (c.monitors.ft_excursions, c.monitors.tracking_excursions, c.monitors.stale_events),
            (0, 0, 0)
        );
        // Enabled again.
        bot.state.status_flags = ENABLED | FT_VALID;
        bot.ft_offset_n = 0.0;
        standing(&mut servo, &mut bot, 5, &mut run);
        assert!(run.events.contains(&ServoEvent::BridgeEnabled { flags: ENABLED | FT_VALID }));
        let first = run.sent[sent_before];
        assert_eq!(first.q_rad, stood_q, "the first setpoint is where the robot stands");
        assert!(first.qd_rad_s.iter().chain(&first.qdd_rad_s2).all(|v| *v == 0.0));
        assert_eq!(first.mode, ServoMode::Holding as u32);
        assert_eq!(first.sequence, run.sent[sent_before - 1].sequence + 1, "sequence counts sent setpoints");
        servo.command(ServoCommand::Resume).unwrap();
        drive(&mut servo, &mut bot, 9000, None, &mut run);
        assert!(run.events.contains(&ServoEvent::PlanFinished { id: 7 }));
        assert_eq!(servo.mode(), ServoMode::Holding);
        // The replay re-entered the plan where it stopped, with the plan's timing.
        let resumed =
            (sent_before..run.sent.len()).find(|&i| run.sent[i].mode == ServoMode::Replaying as u32).unwrap();
        assert!((0.0..=DT).contains(&(run.plan_t[resumed] - t_stop)), "{}", run.plan_t[resumed]);
        assert_eq!(servo.counters().limit_rejections, 0);
        check_stream(&robot(), &run.sent[..sent_before]);
        check_stream(&robot(), &run.sent[sent_before..]);
        let c = servo.counters();
        assert_eq!((c.monitors.ft_excursions, c.monitors.tracking_excursions), (0, 0));
    }
}

/// `FAULT` while approaching: held at once, resumable at the approach's target.
#[test]
fn a_fault_while_approaching_holds_and_resume_approaches_the_same_target() {
    let (mut servo, mut bot, mut run) = started(20);
    assert_eq!(servo.mode(), ServoMode::Approaching);
    let start = sine_plan(&robot(), 1.0).track.start_s();
    bot.stand(ENABLED | FAULT | FT_VALID);
    standing(&mut servo, &mut bot, 50, &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert_eq!(servo.resume_time_s(), Some(start));
    bot.state.status_flags = ENABLED | FT_VALID;
    standing(&mut servo, &mut bot, 3, &mut run);
    servo.command(ServoCommand::Resume).unwrap();
    drive(&mut servo, &mut bot, 12_000, None, &mut run);
    assert!(run.events.contains(&ServoEvent::PlanFinished { id: 7 }));
    assert_eq!(servo.counters().bridge_disabled_stops, 1);
}

/// A stop keeps what it had: an operator's stays final, a pause stays resumable at the
/// pause's plan time.
#[test]
fn a_disable_during_a_stop_or_a_pause_keeps_what_resumes() {
    for (cmd, resumable) in [(ServoCommand::Stop, false), (ServoCommand::Pause, true)] {
        let (mut servo, mut bot, mut run) = started(3000);
        servo.command(cmd).unwrap();
        let paused_at = servo.resume_time_s();
        drive(&mut servo, &mut bot, 3, None, &mut run);
        assert!(matches!(servo.mode(), ServoMode::Stopping | ServoMode::Pausing));
        bot.stand(0);
        standing(&mut servo, &mut bot, 10, &mut run);
        assert_eq!(servo.mode(), ServoMode::Holding);
        assert_eq!(servo.counters().bridge_disabled_stops, 1);
        assert_eq!(servo.resume_time_s(), paused_at);
        bot.state.status_flags = ENABLED | FT_VALID;
        standing(&mut servo, &mut bot, 3, &mut run);
        let r = servo.command(ServoCommand::Resume);
        assert_eq!(r.is_ok(), resumable, "{r:?}");
        if !resumable {
            assert_eq!(r, Err(CommandError::NothingToResume));
        }
    }
}

/// A bridge disabled from its first state: nothing is sent, nothing moves, a start is
/// refused; enabled, the first setpoint is its measured position.
#[test]
fn idle_with_a_disabled_bridge_sends_nothing() {
    let (mut servo, mut bot, mut run) = loaded();
    bot.stand(FT_VALID);
    standing(&mut servo, &mut bot, 100, &mut run);
    assert!(run.sent.is_empty());
    assert_eq!(servo.mode(), ServoMode::Idle);
    assert!(matches!(servo.command(ServoCommand::Start), Err(CommandError::BridgeDisabled("disabled", _))));
    assert_eq!(servo.counters().bridge_disabled_stops, 0, "nothing was moving");
    assert_eq!(disabled_events(&run).len(), 1);
    bot.state.q_rad[1] += 0.01; // moved by hand while disabled
    bot.state.status_flags = ENABLED;
    standing(&mut servo, &mut bot, 2, &mut run);
    assert_eq!(run.sent[0].q_rad, bot.state.q_rad);
    servo.command(ServoCommand::Start).unwrap();
}

/// Every state drained in a cycle is validated and counted: a bad state followed by a good
/// one is a rejection, and a disabled state followed by an enabled one still stops a motion.
#[test]
fn every_state_drained_in_a_cycle_is_validated_and_obeyed() {
    let (mut servo, mut bot, mut run) = started(3000);
    let mut sp = Setpoint::zeroed();
    let now = |run: &Run| (run.modes.len() as u64 + 1) * 1_000_000;
    let mut bad = bot.state;
    bad.sequence += 1;
    bad.q_rad[0] = f64::NAN;
    let mut good = bot.state;
    good.sequence += 2;
    assert!(servo.step(Tick::on_time(now(&run)), &[bad, good], &mut sp));
    run.modes.push(servo.mode());
    bot.state.sequence = good.sequence;
    bot.apply(&sp);
    assert_eq!(servo.counters().rejected_states, 1, "the bad state before the good one is counted");
    // Repeats and an older state after a newer one: one repeat (no news), one backwards.
    let newer = bot.state;
    let mut older = newer;
    older.sequence -= 2;
    assert!(servo.step(Tick::on_time(now(&run)), &[newer, newer, older], &mut sp));
    run.modes.push(servo.mode());
    bot.apply(&sp);
    assert_eq!(servo.counters().rejected_states, 2);
    assert_eq!(servo.mode(), ServoMode::Replaying);
    // Disabled, then enabled again within one cycle: the motion stops all the same.
    let mut off = bot.state;
    off.status_flags = 0;
    let mut on = bot.state;
    on.sequence += 1;
    assert!(!servo.step(Tick::on_time(now(&run)), &[off, on], &mut sp), "nothing sent in that cycle");
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert_eq!(servo.counters().bridge_disabled_stops, 1);
    // The last state said enabled: resumable at once.
    servo.command(ServoCommand::Resume).unwrap();
}

/// `FT_VALID` clear while replaying: Eq. 9 suspended and counted per cycle, however far the
/// reading is off; valid again, an excursion trips the reaction as before.
#[test]
fn an_invalid_ft_reading_suspends_gamma_m_and_is_counted() {
    let (mut servo, mut bot, mut run) = started(3000);
    assert_eq!(servo.mode(), ServoMode::Replaying);
    bot.ft_offset_n = 50.0;
    drive_with(&mut servo, &mut bot, 100, &mut run, |_, mut s| {
        s.status_flags &= !FT_VALID;
        Some(s)
    });
    assert_eq!(servo.mode(), ServoMode::Replaying);
    let c = servo.counters();
    assert_eq!((c.monitors.ft_excursions, c.ft_suspended_cycles), (0, 100));
    assert_eq!(run.events.iter().filter(|e| **e == ServoEvent::FtSuspended).count(), 1);
    drive(&mut servo, &mut bot, 10, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Pausing, "a valid reading off by 50 N pauses");
    // The third trips the pause; the states answering the LAG replay setpoints still in
    // flight are compared too.
    assert_eq!(servo.counters().monitors.ft_excursions, 3 + LAG as u64);
}

/// The configured allowance widens Eq. 9's bound on top of the plan's γ_M (1 N here): a
/// reading 1.5 N off passes with 1 N of allowance, one 2.5 N off does not.
#[test]
fn the_ft_allowance_adds_to_gamma_m() {
    let robot = robot();
    let mut m = monitors(Reaction::Pause, Reaction::Stop);
    m.ft_allowance_force_n = 1.0;
    let mut servo = Servo::new(settings(&robot, m)).unwrap();
    servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))).unwrap();
    let (mut bot, mut run) = (Robot1::new(&robot, q0(&robot)), Run::new());
    drive(&mut servo, &mut bot, 2, None, &mut run);
    servo.command(ServoCommand::Start).unwrap();
    drive(&mut servo, &mut bot, 3000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Replaying);
    bot.ft_offset_n = 1.5;
    drive(&mut servo, &mut bot, 100, None, &mut run);
    assert_eq!((servo.mode(), servo.counters().monitors.ft_excursions), (ServoMode::Replaying, 0));
    bot.ft_offset_n = 2.5;
    drive(&mut servo, &mut bot, 10, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Pausing);
    // Without the allowance the 1.5 N reading alone pauses.
    let (mut servo, mut bot, mut run) = started(3000);
    bot.ft_offset_n = 1.5;
    drive(&mut servo, &mut bot, 10, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Pausing);
}

/// The round trip of the in-process robot: setpoint k is named by the state published
/// after setpoint k + LAG, which the servo reads one cycle later: (LAG + 1) periods.
#[test]
fn round_trip_is_lag_plus_one_periods_and_the_link_is_reported() {
    let (mut servo, mut bot, mut run) = loaded();
    assert_eq!(servo.bridge_link(0), (bridge_link::NEVER_SEEN, u64::MAX));
    drive(&mut servo, &mut bot, 2000, None, &mut run);
    let h = servo.round_trip();
    let want = (LAG as f64 + 1.0) * DT * 1e9;
    assert!(h.len() > 1900, "{}", h.len());
    for v in [h.value_at_quantile(0.5), h.value_at_quantile(0.99), h.max()] {
        assert!((v as f64 - want).abs() <= want * 1e-3, "{v} ns vs {want}");
    }
    let now = (run.modes.len() as u64 + 1) * 1_000_000;
    assert_eq!(servo.bridge_link(now), (bridge_link::FRESH, 1_000_000));
    assert_eq!(servo.bridge().flags, ENABLED | FT_VALID);
    let mut st: State = bot.state;
    st.sequence += 1;
    st.peer_late_packets = 7;
    st.rejected_inputs = 3;
    let mut sp = Setpoint::zeroed();
    servo.step(Tick::on_time(now), &[st], &mut sp);
    assert_eq!((servo.bridge().peer_late_packets, servo.bridge().rejected_inputs), (7, 3));
    drive(&mut servo, &mut bot, 30, Some(0), &mut run);
    let (link, age) = servo.bridge_link(now + 30_000_000);
    assert_eq!((link, age), (bridge_link::STALE, 30_000_000));
}

/// A robot interface that names the newest setpoint in `last_setpoint_sequence` but
/// measures where the robot was `behind` cycles earlier (a KR C4 through RSI shows a
/// correction in AIPos a few IPO cycles after it was sent): with `tracking_lag_cycles`
/// covering that delay the replay runs without a tracking excursion; without it, the same
/// run trips the monitor; a robot that stands still trips it with the lag too.
#[test]
fn the_tracking_lag_covers_a_following_delay_but_not_a_standing_robot() {
    const BEHIND: usize = 10;
    for (lag_cycles, stands, trips) in [(12, false, false), (0, false, true), (12, true, true)] {
        let robot = robot();
        let mut m = monitors(Reaction::Pause, Reaction::Stop);
        // The sine plan moves at most 0.08 rad/s: 10 cycles behind is up to 0.8 mrad.
        m.tracking_max_rad = 2e-4;
        m.tracking_lag_cycles = lag_cycles;
        let mut servo = Servo::new(settings(&robot, m)).unwrap();
        servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))).unwrap();
        let mut st = State::zeroed();
        st.q_rad = q0(&robot);
        // No F/T reading: this test is about positions (γ_M suspended).
        st.status_flags = ENABLED;
        let mut sent: Vec<Setpoint> = Vec::new();
        let mut sp = Setpoint::zeroed();
        for k in 0..3000u64 {
            st.sequence = k + 1;
            if servo.step(Tick::on_time((k + 1) * 1_000_000), &[st], &mut sp) {
                sent.push(sp);
                st.last_setpoint_sequence = sp.sequence;
                if !stands && sent.len() > BEHIND {
                    st.q_rad = sent[sent.len() - 1 - BEHIND].q_rad;
                }
            }
            if k == 2 {
                servo.command(ServoCommand::Start).unwrap();
            }
            while servo.pop_event().is_some() {}
        }
        let excursions = servo.counters().monitors.tracking_excursions;
        assert_eq!(excursions > 0, trips, "lag {lag_cycles}, stands {stands}: {excursions} excursions");
        if !trips {
            assert_eq!(servo.mode(), ServoMode::Replaying, "the replay went on");
        }
    }
}

/// The automatic start waits for a valid F/T reading; an operator's start does not.
#[test]
fn start_with_ft_waits_for_a_valid_reading() {
    let (mut servo, mut bot, mut run) = loaded();
    bot.state.status_flags = ENABLED;
    drive(&mut servo, &mut bot, 2, None, &mut run);
    assert_eq!(servo.command(ServoCommand::StartWithFt), Err(CommandError::FtNotValid));
    assert_eq!(servo.mode(), ServoMode::Idle);
    bot.state.status_flags = ENABLED | FT_VALID;
    standing(&mut servo, &mut bot, 1, &mut run);
    servo.command(ServoCommand::StartWithFt).unwrap();
    assert_eq!(servo.mode(), ServoMode::Approaching);
    let (mut servo, mut bot, mut run) = loaded();
    bot.state.status_flags = ENABLED;
    drive(&mut servo, &mut bot, 2, None, &mut run);
    servo.command(ServoCommand::Start).unwrap();
    assert_eq!(servo.mode(), ServoMode::Approaching);
}

/// Eq. 9's planned wrench is taken where the robot is between two setpoints: a measured q
/// on the chord between two replayed setpoints is judged at the interpolated plan time.
#[test]
fn a_robot_between_two_setpoints_is_judged_at_the_plan_time_between() {
    let (servo, _, run) = started(3000);
    assert_eq!(servo.mode(), ServoMode::Replaying);
    let n = run.sent.len();
    let (a, b) = (&run.sent[n - 5], &run.sent[n - 4]);
    assert_eq!((a.mode, b.mode, b.sequence), (ServoMode::Replaying as u32, a.mode, a.sequence + 1));
    let (ta, tb) = (run.plan_t[n - 5], run.plan_t[n - 4]);
    for f in [0.25, 0.5, 0.9] {
        let q: [f64; 6] = core::array::from_fn(|i| a.q_rad[i] + f * (b.q_rad[i] - a.q_rad[i]));
        let (mode, t, _) = servo.judged_setpoint(&q, b.sequence).unwrap();
        assert_eq!(mode, ServoMode::Replaying);
        assert!((t - (ta + f * (tb - ta))).abs() < 1e-12, "f {f}: {t} vs {ta}..{tb}");
    }
    // Exactly at a setpoint: its own plan time.
    assert_eq!(servo.judged_setpoint(&b.q_rad, b.sequence).unwrap().1, tb);
}

/// A bridge that keeps reporting, fresh and enabled, but names the same old setpoint (the
/// robot stands while the plan would run on): once the named setpoint is more than
/// `MAX_FOLLOW_LAG_S` behind, the stale reaction (here a stop) comes, once, and the plan
/// time stops advancing with the stop; a bridge whose lag stays below the bound never trips.
#[test]
fn a_robot_that_stands_while_its_bridge_reports_on_is_stopped() {
    let bound = (super::MAX_FOLLOW_LAG_S / DT).ceil() as usize;
    for (stuck, trips) in [(true, true), (false, false)] {
        let (mut servo, mut bot, mut run) = started(1500);
        assert_eq!(servo.mode(), ServoMode::Replaying);
        let frozen = bot.state.last_setpoint_sequence;
        let mut sequence = bot.state.sequence;
        drive_with(&mut servo, &mut bot, bound + 50, &mut run, |_, mut st| {
            sequence += 1;
            st.sequence = sequence;
            // No F/T reading (its monitor would notice a standing robot first).
            st.status_flags = ENABLED;
            if stuck {
                st.last_setpoint_sequence = frozen;
            }
            Some(st)
        });
        let c = servo.counters();
        assert_eq!(
            c.monitors.not_following_events,
            u64::from(trips),
            "stuck {stuck}: {c:?} {:?} frozen {frozen}",
            servo.mode()
        );
        assert_eq!(c.monitors.stale_events, 0, "states kept coming");
        if trips {
            assert!(matches!(servo.mode(), ServoMode::Stopping | ServoMode::Holding), "{:?}", servo.mode());
            let alarm = run.events.iter().find_map(|e| match e {
                ServoEvent::Alarm { alarm: Alarm::NotFollowing { behind_ms }, reaction: Reaction::Stop } => {
                    Some(*behind_ms)
                }
                _ => None,
            });
            let behind_ms = alarm.expect("a not-following alarm with the stale reaction");
            assert!(behind_ms > 1e3 * super::MAX_FOLLOW_LAG_S, "{behind_ms} ms");
        } else {
            assert_eq!(servo.mode(), ServoMode::Replaying);
        }
    }
}

/// The not-following monitor counts from the start of a motion: after a long hold, a
/// bridge that names no setpoint yet (a restarted one, `last_setpoint_sequence` 0) in the
/// first cycles of the approach is not behind, and the motion goes on.
#[test]
fn a_bridge_that_has_not_named_a_setpoint_of_a_new_motion_yet_is_not_behind() {
    let (mut servo, mut bot, mut run) = loaded();
    let bound = (super::MAX_FOLLOW_LAG_S / DT).ceil() as usize;
    // Holding long enough that the whole hold is far beyond the bound.
    standing(&mut servo, &mut bot, 3 * bound, &mut run);
    servo.command(ServoCommand::Start).unwrap();
    let mut sequence = bot.state.sequence;
    drive_with(&mut servo, &mut bot, 600, &mut run, |k, mut st| {
        sequence += 1;
        st.sequence = sequence;
        st.status_flags = ENABLED;
        if k < 20 {
            st.last_setpoint_sequence = 0;
        }
        Some(st)
    });
    assert_eq!(servo.counters().monitors.not_following_events, 0);
    assert!(matches!(servo.mode(), ServoMode::Approaching | ServoMode::Replaying), "{:?}", servo.mode());
}
