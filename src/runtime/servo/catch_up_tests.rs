//! Overruns (mock clock): a setpoint is the commanded state at its cycle's deadline, the
//! motion advances over skipped deadlines up to `MAX_CATCH_UP_S` and slips beyond, so a
//! bridge playing setpoints back on their `time_ns` sees the plan at the wall clock's pace.

use std::collections::BTreeMap;

use orbitrig_ipc::{ServoMode, Setpoint};

use super::{MAX_CATCH_UP_S, Servo, ServoCommand, Tick};
use crate::runtime::config::Reaction;
use crate::runtime::servo_tests::{DT, Robot1, monitors, q0, robot, settings, sine_plan};

const P_NS: u64 = 1_000_000;

/// Runs a servo through a whole plan (approach, replay, stop); `skips` maps a cycle's
/// deadline index to the deadlines overrun before it, and `late_ns` makes every cycle wake
/// that much after its deadline. Returns the setpoints sent, by deadline index, and the servo.
fn run(skips: &BTreeMap<u64, u64>, late_ns: u64) -> (BTreeMap<u64, Setpoint>, Servo) {
    let robot = robot();
    let mut servo = Servo::new(settings(&robot, monitors(Reaction::Warn, Reaction::Stop))).unwrap();
    servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))).unwrap();
    let mut bot = Robot1::new(&robot, q0(&robot));
    let mut sent = BTreeMap::new();
    let mut sp = Setpoint::zeroed();
    let mut d = 1u64;
    let mut cycles = 0;
    while cycles < 30_000 {
        let skipped = skips.get(&d).copied().unwrap_or(0);
        d += skipped;
        let tick = Tick { deadline_ns: d * P_NS, now_ns: d * P_NS + late_ns, skipped };
        if servo.step(tick, core::slice::from_ref(&bot.state), &mut sp) {
            assert_eq!(sp.time_ns, d * P_NS, "stamped with its deadline, not the wake time");
            sent.insert(d, sp);
            bot.apply(&sp);
        }
        if cycles == 2 {
            servo.command(ServoCommand::Start).unwrap();
        }
        if cycles > 10 && servo.mode() == ServoMode::Holding {
            break;
        }
        d += 1;
        cycles += 1;
    }
    assert_eq!(servo.mode(), ServoMode::Holding, "the plan ran to its end");
    (sent, servo)
}

fn same_state(a: &Setpoint, b: &Setpoint) -> bool {
    a.mode == b.mode && a.q_rad == b.q_rad && a.qd_rad_s == b.qd_rad_s && a.qdd_rad_s2 == b.qdd_rad_s2
}

#[test]
fn skipped_deadlines_are_caught_up_so_each_setpoint_is_the_state_at_its_deadline() {
    let bound = (MAX_CATCH_UP_S / DT).floor() as u64;
    // Overruns in the approach (cycle 40), the replay (several, up to the bound) and the stop.
    let late: BTreeMap<u64, u64> =
        [(40, 3), (1_500, 1), (2_000, 7), (2_600, bound), (4_000, 12)].into_iter().collect();
    let (regular, _) = run(&BTreeMap::new(), 0);
    let (overrun, servo) = run(&late, 300_000);
    let stop_at = regular.iter().rev().find(|(_, s)| s.mode == ServoMode::Replaying as u32).unwrap().0;
    assert!(*stop_at > 4_100, "the overruns fall before the stop ({stop_at})");
    // Every setpoint of the overrun run is the one the regular run sent at that deadline:
    // the wake-up lateness and the skipped deadlines do not reach the motion.
    for (d, s) in &overrun {
        let r = regular.get(d).unwrap_or_else(|| panic!("regular run sent nothing at {d}"));
        assert!(same_state(s, r), "deadline {d}: {s:?} vs {r:?}");
    }
    let skipped: u64 = late.values().sum();
    assert_eq!(overrun.len() as u64 + skipped, regular.len() as u64);
    let c = servo.counters();
    assert_eq!((c.caught_up_periods, c.slipped_periods, c.limit_rejections), (skipped, 0, 0));
}

#[test]
fn an_overrun_beyond_the_bound_slips_the_plan_by_the_rest() {
    let bound = (MAX_CATCH_UP_S / DT).floor() as u64;
    let extra = 15;
    let (regular, _) = run(&BTreeMap::new(), 0);
    let (slipped, servo) = run(&[(2_000, bound + extra)].into_iter().collect(), 0);
    for (d, s) in &slipped {
        // Before the overrun as in the regular run; after it, `extra` periods behind it.
        let want = if *d < 2_000 { regular.get(d) } else { regular.get(&(d - extra)) };
        let want = want.unwrap_or_else(|| panic!("no regular setpoint for {d}"));
        assert!(same_state(s, want), "deadline {d}");
    }
    let c = servo.counters();
    assert_eq!((c.caught_up_periods, c.slipped_periods, c.limit_rejections), (bound, extra, 0));
}

#[test]
fn overruns_across_the_end_of_the_replay_and_through_the_stop_change_nothing_either() {
    let (regular, _) = run(&BTreeMap::new(), 0);
    let end = *regular.iter().rev().find(|(_, s)| s.mode == ServoMode::Replaying as u32).unwrap().0;
    for at in end - 3..=end + 3 {
        let late: BTreeMap<u64, u64> = [(at, 5), (at + 40, 2)].into_iter().collect();
        let (overrun, servo) = run(&late, 0);
        for (d, s) in &overrun {
            let r = regular.get(d).unwrap_or_else(|| panic!("overrun at {at}: nothing regular at {d}"));
            assert!(same_state(s, r), "overrun at {at}, deadline {d}: {s:?} vs {r:?}");
        }
        assert_eq!(servo.counters().limit_rejections, 0);
    }
}
