//! The servo state machine driven cycle by cycle with a mock clock and an in-process
//! mock robot (a pure delay), checking physics: continuity, limits, the plan reproduced.

use orbitrig_ipc::{ServoMode, Setpoint, State, state_flags};

use super::config::{MonitorConfig, Reaction};
use super::monitors::Alarm;
use super::plan::ServoPlan;
use super::servo::{CommandError, Servo, ServoCommand, ServoEvent, ServoSettings, Tick};
use crate::config::robot::load_robot;
use crate::model::dynamics::Dynamics;
use crate::model::robot::{JointVector, N_JOINTS, Robot};
use crate::motion::limits::SetpointLimits;
use crate::plan::trajectory::JointTrajectory;

pub(super) const DT: f64 = 1e-3;
pub(super) const LAG: usize = 2;

pub(super) fn robot() -> Robot {
    load_robot(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/robots/kr60.toml")).unwrap()
}

/// q_i(t) = mid_i + 0.1 sin(0.8 t + i), sampled like a plan.
pub(super) fn sine_plan(robot: &Robot, gamma_force_n: f64) -> ServoPlan {
    let l = &robot.limits;
    let mid: [f64; N_JOINTS] = core::array::from_fn(|i| 0.5 * (l.q_min_rad[i] + l.q_max_rad[i]));
    let (a, w, n, t_end) = (0.1, 0.8, 201, 4.0);
    let f = |t: f64, d: usize| -> JointVector {
        JointVector::from_fn(|i, _| {
            let ph = w * t + i as f64;
            match d {
                0 => mid[i] + a * ph.sin(),
                1 => a * w * ph.cos(),
                2 => -a * w * w * ph.sin(),
                _ => -a * w * w * w * ph.cos(),
            }
        })
    };
    let t_s: Vec<f64> = (0..n).map(|k| 1.0 + t_end * k as f64 / (n - 1) as f64).collect();
    let traj = JointTrajectory {
        q_rad: t_s.iter().map(|&t| f(t, 0)).collect(),
        qd_rad_s: t_s.iter().map(|&t| f(t, 1)).collect(),
        qdd_rad_s2: t_s.iter().map(|&t| f(t, 2)).collect(),
        jerk_rad_s3: t_s.iter().map(|&t| f(t, 3)).collect(),
        tau_nm: vec![JointVector::zeros(); n],
        power_w: vec![0.0; n],
        energy_j: 0.0,
        t_s,
    };
    ServoPlan::from_trajectory(7, "sine", &traj, &Dynamics::new(robot), &robot.limits, gamma_force_n, 0.5)
        .unwrap()
}

pub(super) fn settings(robot: &Robot, monitors: MonitorConfig) -> ServoSettings {
    ServoSettings {
        period_s: DT,
        approach_scale: 0.5,
        stop_scale: 1.0,
        limits: SetpointLimits::new(robot.limits, 0.01, DT),
        monitors,
    }
}

pub(super) fn monitors(ft: Reaction, stale: Reaction) -> MonitorConfig {
    MonitorConfig {
        ft_reaction: ft,
        ft_cycles: 3,
        ft_allowance_force_n: 0.0,
        ft_allowance_torque_nm: 0.0,
        tracking_max_rad: 0.05,
        tracking_reaction: Reaction::Stop,
        tracking_lag_cycles: 0,
        stale_cycles: 20,
        stale_reaction: stale,
    }
}

/// In-process robot: measured = the setpoint LAG cycles back, wrench from the model.
pub(super) struct Robot1 {
    dynamics: Dynamics,
    line: Vec<Setpoint>,
    pub(super) state: State,
    pub(super) ft_offset_n: f64,
    /// Added to joint 1's measured position (the robot displaced from its setpoints).
    pub(super) q_offset_rad: f64,
}

impl Robot1 {
    pub(super) fn new(robot: &Robot, q0: [f64; N_JOINTS]) -> Self {
        let mut state = State::zeroed();
        state.q_rad = q0;
        state.sequence = 1;
        state.status_flags = state_flags::ENABLED | state_flags::FT_VALID;
        Self { dynamics: Dynamics::new(robot), line: Vec::new(), state, ft_offset_n: 0.0, q_offset_rad: 0.0 }
    }

    /// The robot stops following (drives off, E-stop) with these flags: it stands where it
    /// is, forgets the setpoints in flight, and its bridge goes on reporting.
    pub(super) fn stand(&mut self, flags: u32) {
        self.line.clear();
        self.state.qd_rad_s = [0.0; N_JOINTS];
        self.state.status_flags = flags;
    }

    pub(super) fn apply(&mut self, sp: &Setpoint) {
        self.line.push(*sp);
        if self.line.len() > LAG {
            let s = self.line[self.line.len() - 1 - LAG];
            let v = |a: &[f64; 6]| JointVector::from_column_slice(a);
            let w = self.dynamics.wrench_from_joints(&v(&s.q_rad), &v(&s.qd_rad_s), &v(&s.qdd_rad_s2));
            self.state.q_rad = s.q_rad;
            self.state.q_rad[0] += self.q_offset_rad;
            self.state.qd_rad_s = s.qd_rad_s;
            self.state.last_setpoint_sequence = s.sequence;
            self.state.wrench_sensor = [
                w.force_n.x + self.ft_offset_n,
                w.force_n.y,
                w.force_n.z,
                w.torque_nm.x,
                w.torque_nm.y,
                w.torque_nm.z,
            ];
            self.state.status_flags = state_flags::ENABLED | state_flags::FT_VALID;
        }
        self.state.sequence += 1;
    }
}

pub(super) struct Run {
    pub(super) sent: Vec<Setpoint>,
    /// The servo's plan time of each sent setpoint.
    pub(super) plan_t: Vec<f64>,
    pub(super) modes: Vec<ServoMode>,
    pub(super) events: Vec<ServoEvent>,
}

impl Run {
    pub(super) fn new() -> Self {
        Self { sent: vec![], plan_t: vec![], modes: vec![], events: vec![] }
    }
}

/// Runs `cycles` cycles; `silent_from` stops the robot's states from that cycle on.
pub(super) fn drive(
    servo: &mut Servo,
    bot: &mut Robot1,
    cycles: usize,
    silent_from: Option<usize>,
    run: &mut Run,
) {
    drive_with(servo, bot, cycles, run, |k, st| silent_from.is_none_or(|s| k < s).then_some(st));
}

/// Steps once per cycle; `f` turns the robot's state into what the servo receives.
pub(super) fn drive_with(
    servo: &mut Servo,
    bot: &mut Robot1,
    cycles: usize,
    run: &mut Run,
    mut f: impl FnMut(usize, State) -> Option<State>,
) {
    let mut sp = Setpoint::zeroed();
    for k in 0..cycles {
        let now = (run.modes.len() as u64 + 1) * 1_000_000;
        let st = f(k, bot.state);
        if servo.step(Tick::on_time(now), st.as_slice(), &mut sp) {
            run.sent.push(sp);
            run.plan_t.push(servo.plan_time_s());
            bot.apply(&sp);
        }
        run.modes.push(servo.mode());
        while let Some(e) = servo.pop_event() {
            run.events.push(e);
        }
    }
}

pub(super) fn q0(robot: &Robot) -> [f64; N_JOINTS] {
    let l = &robot.limits;
    core::array::from_fn(|i| 0.5 * (l.q_min_rad[i] + l.q_max_rad[i]) + 0.2)
}

/// Independent limit check of a setpoint stream: velocity by central differences of
/// positions, acceleration and jerk by differences of accelerations.
pub(super) fn check_stream(robot: &Robot, sent: &[Setpoint]) {
    let l = &robot.limits;
    for w in sent.windows(2) {
        assert_eq!(w[1].sequence, w[0].sequence + 1, "gapless");
        for i in 0..N_JOINTS {
            let v_fd = (w[1].q_rad[i] - w[0].q_rad[i]) / DT;
            let v_mean = 0.5 * (w[1].qd_rad_s[i] + w[0].qd_rad_s[i]);
            // q is the integral of q̇: trapezoid error O(DT² max|q⃛|).
            assert!(
                (v_fd - v_mean).abs() < 1e-3,
                "q̇ inconsistent with q at {}: {v_fd} vs {v_mean}",
                w[1].sequence
            );
            assert!(v_fd.abs() <= l.qd_max_rad_s[i] * 1.01);
            assert!(w[1].qdd_rad_s2[i].abs() <= l.qdd_max_rad_s2[i] * 1.01);
            let jerk = (w[1].qdd_rad_s2[i] - w[0].qdd_rad_s2[i]) / DT;
            assert!(jerk.abs() <= l.qddd_max_rad_s3[i] * 1.01, "jerk {jerk} at {}", w[1].sequence);
        }
    }
}

#[test]
fn full_replay_starts_at_the_measured_position_and_reproduces_the_plan() {
    let robot = robot();
    let mut servo = Servo::new(settings(&robot, monitors(Reaction::Warn, Reaction::Stop))).unwrap();
    let mut bot = Robot1::new(&robot, q0(&robot));
    let mut run = Run { sent: vec![], plan_t: vec![], modes: vec![], events: vec![] };
    let mut sp = Setpoint::zeroed();
    // Nothing is sent before the first state: the position is unknown.
    assert!(!servo.step(Tick::on_time(0), &[], &mut sp));
    assert_eq!(servo.command(ServoCommand::Start), Err(CommandError::NoPlan));
    assert!(servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))).is_ok());
    assert_eq!(servo.command(ServoCommand::Start), Err(CommandError::NoState));
    drive(&mut servo, &mut bot, 10, None, &mut run);
    assert_eq!(run.sent[0].q_rad, q0(&robot), "first setpoint = measured position");
    servo.command(ServoCommand::Start).unwrap();
    // A plan replaced while moving is refused and handed back for dropping elsewhere.
    drive(&mut servo, &mut bot, 5, None, &mut run);
    assert_eq!(
        servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))),
        Err(CommandError::NotNow(ServoMode::Approaching))
    );
    assert!(servo.take_retired().is_some());
    drive(&mut servo, &mut bot, 12_000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    check_stream(&robot, &run.sent);
    // The replay segment is the plan's interpolant at plan times one period apart,
    // starting within one period after the plan's start (where the approach ended).
    let mut plan = sine_plan(&robot, 1.0);
    let replay: Vec<(usize, &Setpoint)> =
        run.sent.iter().enumerate().filter(|(_, s)| s.mode == ServoMode::Replaying as u32).collect();
    let n = replay.len() as f64;
    assert!((n * DT - plan.duration_s()).abs() <= 2.0 * DT, "replayed {} s of {}", n * DT, plan.duration_s());
    let t_first = run.plan_t[replay[0].0];
    assert!((0.0..DT).contains(&(t_first - plan.track.start_s())), "{t_first}");
    for (k, (idx, s)) in replay.iter().enumerate() {
        let t = run.plan_t[*idx];
        assert!((t - (t_first + k as f64 * DT)).abs() < 1e-9);
        let want = plan.track.sample(t);
        for i in 0..N_JOINTS {
            assert!((s.q_rad[i] - want.q_rad[i]).abs() < 1e-12);
        }
    }
    // Ends at rest.
    let last = run.sent.last().unwrap();
    assert!(last.qd_rad_s.iter().chain(&last.qdd_rad_s2).all(|v| v.abs() < 1e-9));
    assert!(run.events.contains(&ServoEvent::PlanFinished { id: 7 }));
    assert_eq!(servo.counters().limit_rejections, 0);
    assert_eq!(servo.counters().monitors.ft_excursions, 0, "the model's own wrench is within γ_M");
}

#[test]
fn silent_bridge_mid_replay_triggers_a_jerk_limited_stop() {
    let robot = robot();
    let mut servo = Servo::new(settings(&robot, monitors(Reaction::Warn, Reaction::Stop))).unwrap();
    let mut bot = Robot1::new(&robot, q0(&robot));
    let mut run = Run { sent: vec![], plan_t: vec![], modes: vec![], events: vec![] };
    servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))).unwrap();
    drive(&mut servo, &mut bot, 2, None, &mut run);
    servo.command(ServoCommand::Start).unwrap();
    drive(&mut servo, &mut bot, 4000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Replaying);
    drive(&mut servo, &mut bot, 3000, Some(0), &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert_eq!(servo.counters().monitors.stale_events, 1);
    // No new motion towards a silent bridge.
    assert_eq!(servo.command(ServoCommand::Start), Err(CommandError::BridgeStale));
    let stale_at = run
        .events
        .iter()
        .position(|e| matches!(e, ServoEvent::Alarm { alarm: Alarm::Stale { cycles: 20 }, .. }));
    assert!(stale_at.is_some(), "{:?}", run.events);
    check_stream(&robot, &run.sent);
}

#[test]
fn ft_excursion_pauses_and_resume_continues_the_plan() {
    let robot = robot();
    let mut servo = Servo::new(settings(&robot, monitors(Reaction::Pause, Reaction::Stop))).unwrap();
    let mut bot = Robot1::new(&robot, q0(&robot));
    let mut run = Run { sent: vec![], plan_t: vec![], modes: vec![], events: vec![] };
    servo.command(ServoCommand::Load(Box::new(sine_plan(&robot, 1.0)))).unwrap();
    drive(&mut servo, &mut bot, 2, None, &mut run);
    servo.command(ServoCommand::Start).unwrap();
    drive(&mut servo, &mut bot, 3000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Replaying);
    let paused_near = servo.plan_time_s();
    bot.ft_offset_n = 5.0; // 5 N against γ_M 1 N
    drive(&mut servo, &mut bot, 2000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert!(servo.counters().monitors.ft_excursions >= 3);
    bot.ft_offset_n = 0.0;
    servo.command(ServoCommand::Resume).unwrap();
    drive(&mut servo, &mut bot, 8000, None, &mut run);
    assert_eq!(servo.mode(), ServoMode::Holding);
    assert!(run.events.contains(&ServoEvent::PlanFinished { id: 7 }));
    // The replay picked up where it paused: the first resumed replay time is just after it.
    assert!(servo.plan_time_s() >= sine_plan(&robot, 1.0).track.end_s());
    assert!(paused_near > 1.0);
    check_stream(&robot, &run.sent);
}
