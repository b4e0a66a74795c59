//! `orbitrig serve`: the threads and the wiring.
//!
//! - servo thread: RT set-up, its own iceoryx2 node and ports, a fixed-rate loop that sleeps
//!   to an absolute deadline, reads the newest state, steps the [`Servo`], sends the
//!   setpoint, publishes status; it never blocks on another thread (only `try_` calls).
//!   The step allocates nothing; iceoryx2 0.10's `send` allocates and frees one small block
//!   per sample (measured in `tests/transport_alloc.rs`).
//! - planner/control thread: serves `control` requests, plans or loads plans through a
//!   [`PlanSource`] and hands them to the servo over a crossbeam channel; drops retired plans.
//! - the calling thread: logs the servo's events through `tracing` until the servo ends.
//! - record writer (if `[record]` is enabled): drains the per-cycle record ring the servo
//!   pushes into (one lock-free push per cycle) into a CSV file ([`super::record`]).
//!
//! Shutdown (SIGINT/SIGTERM via `ctrlc`, or the caller's flag): a jerk-limited stop to
//! standstill, then the threads end and [`run`] returns the report.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, bounded};
use hdrhistogram::Histogram;
use orbitrig_ipc::messages::read_text;
use orbitrig_ipc::{
    ControlCommand, ControlResponse, ControlResult, ControlServer, DaemonPorts, ServiceNames, ServoMode,
    Setpoint, State, Status,
};

use super::config::DaemonConfig;
use super::event_log::{LogEvent, LogThrottle, log_event};
use super::notify::{Notifier, ServicePulse};
use super::plan::{PlanSource, ServoPlan};
use super::record::{CycleClock, CycleRecord, RecordRing, Recorder, RecorderStartError};
use super::servo::{CommandError, Servo, ServoCommand, ServoCounters, ServoSettings, Tick};
use crate::config::error::cut_at_word;
use crate::model::robot::Robot;
use crate::motion::limits::SetpointLimits;
use crate::rt::{RtReport, monotonic_ns, setup_current_thread, sleep_until_ns};

/// How to run the daemon.
#[derive(Debug)]
pub struct DaemonOptions {
    /// The configuration.
    pub config: DaemonConfig,
    /// The robot (limits of the setpoint check and the generator).
    pub robot: Robot,
    /// A plan to load at start.
    pub initial_plan: Option<Box<ServoPlan>>,
    /// A plan source argument to load at start (used if `initial_plan` is None).
    pub initial_request: Option<String>,
    /// Start the loaded plan as soon as the bridge reports a state.
    pub autostart: bool,
    /// End once a started plan has finished and the robot holds.
    pub exit_when_finished: bool,
    /// Wall-clock speed-up: the loop runs `speed` times faster than the servo period
    /// while the setpoints keep the nominal period (a fast look, not real time).
    pub speed: f64,
}

/// What a daemon run did.
#[derive(Debug, Clone)]
pub struct DaemonReport {
    /// RT set-up outcome.
    pub rt: RtReport,
    /// Servo counters.
    pub counters: ServoCounters,
    /// Cycles run.
    pub cycles: u64,
    /// Missed deadlines.
    pub missed_cycles: u64,
    /// Lateness percentiles (ns): p50, p99, p99.9, max.
    pub lateness_ns: [u64; 4],
    /// Wall period (ns).
    pub period_ns: u64,
    /// State at the end.
    pub final_mode: ServoMode,
    /// Plan time reached (s).
    pub plan_time_s: f64,
    /// Dead iceoryx2 nodes cleaned at start-up.
    pub dead_nodes_cleaned: u64,
    /// Wake-up lateness of every cycle (ns).
    pub lateness_histogram: Histogram<u64>,
    /// Round trip setpoint sent → state acknowledging it (ns): p50, p99, max; 0 = none.
    pub round_trip_ns: [u64; 3],
}

/// Why the daemon could not run.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// Transport set-up failed.
    #[error("iceoryx2: {0}")]
    Ipc(#[from] orbitrig_ipc::IpcError),
    /// The initial plan could not be loaded.
    #[error("initial plan: {0}")]
    Plan(#[from] super::plan::PlanLoadError),
    /// A thread could not be spawned or panicked.
    #[error("thread: {0}")]
    Thread(String),
    /// The generator refused the servo period.
    #[error("servo: {0}")]
    Otg(#[from] crate::motion::otg::OtgError),
    /// The per-cycle record could not be started.
    #[error("{0}")]
    Record(#[from] RecorderStartError),
    /// Another daemon holds the service prefix (or its lock could not be taken).
    #[error("daemon on service prefix {prefix}: {holder}")]
    Instance {
        /// The service prefix.
        prefix: String,
        /// Who holds it (not a `source`: its text is already in this message).
        holder: orbitrig_ipc::InstanceError,
    },
}

/// The servo's answer to a command: the outcome and its state right after it.
type Reply = (Result<(), CommandError>, ServoMode);

/// Installs SIGINT and SIGTERM handlers that set the returned flag.
pub fn install_signal_handler() -> Result<Arc<AtomicBool>, ctrlc::Error> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    ctrlc::set_handler(move || f.store(true, Ordering::SeqCst))?;
    Ok(flag)
}

/// Runs the daemon until `shutdown` is set (then stops the robot) or, with
/// `exit_when_finished`, until the plan has been replayed and the robot holds.
pub fn run(
    mut opts: DaemonOptions,
    source: Box<dyn PlanSource>,
    shutdown: Arc<AtomicBool>,
) -> Result<DaemonReport, DaemonError> {
    let names = ServiceNames::new(&opts.config.service_prefix)?;
    // One daemon per prefix: a second one would stream setpoints to the same bridge. Taken
    // before any port is opened; the kernel releases it when this process ends, however.
    let prefix = opts.config.service_prefix.clone();
    let instance = orbitrig_ipc::InstanceLock::acquire(&prefix, "daemon")
        .map_err(|holder| DaemonError::Instance { prefix, holder })?;
    let cfg = &opts.config;
    let period_s = cfg.servo.period_s();
    let settings = ServoSettings {
        period_s,
        approach_scale: cfg.servo.approach_scale,
        stop_scale: cfg.servo.stop_scale,
        limits: SetpointLimits::new(opts.robot.limits, cfg.servo.limit_slack, period_s),
        monitors: cfg.monitors,
    };
    // A faster loop shortens the period, not the bridge's reaction time: keep the stale
    // timeout in wall-clock time.
    let mut settings = settings;
    settings.monitors.stale_cycles = (cfg.monitors.stale_cycles as f64 * opts.speed.max(1.0)).round() as u32;
    let mut servo = Servo::new(settings)?;
    let (cmd_tx, cmd_rx) = bounded::<ServoCommand>(8);
    let (reply_tx, reply_rx) = bounded::<Reply>(8);
    let (retire_tx, retire_rx) = bounded::<Box<ServoPlan>>(8);
    let (log_tx, log_rx) = bounded::<LogEvent>(256);
    let mode = Arc::new(AtomicU32::new(ServoMode::Idle as u32));
    let servo_done = Arc::new(AtomicBool::new(false));

    let mut source = source;
    let initial_plan = match (opts.initial_plan.take(), opts.initial_request.take()) {
        (Some(p), _) => Some(p),
        (None, Some(arg)) => {
            let p = Box::new(source.load(&arg)?);
            tracing::info!(plan = %p.label, id = p.id, duration_s = p.duration_s(), "plan loaded");
            Some(p)
        }
        (None, None) => None,
    };
    // Loaded before the servo thread runs: once it does, a first state out of range could
    // fault it before a queued load arrives, and a refused load would end the control service.
    let initial_plan = match initial_plan {
        Some(p) => {
            let (id, label) = (p.id, p.label.clone());
            servo
                .command(ServoCommand::Load(p))
                .map_err(|e| DaemonError::Thread(format!("initial plan refused by the servo: {e}")))?;
            Some((id, label))
        }
        None => None,
    };
    let ch = Channels {
        cmd_tx,
        cmd_rx,
        reply_tx,
        reply_rx,
        retire_tx,
        retire_rx,
        log_tx,
        log_rx,
        mode,
        servo_done,
    };
    let report = run_threads(opts, source, shutdown, names, servo, initial_plan, ch);
    drop(instance);
    report
}

struct Channels {
    cmd_tx: Sender<ServoCommand>,
    cmd_rx: Receiver<ServoCommand>,
    reply_tx: Sender<Reply>,
    reply_rx: Receiver<Reply>,
    retire_tx: Sender<Box<ServoPlan>>,
    retire_rx: Receiver<Box<ServoPlan>>,
    log_tx: Sender<LogEvent>,
    log_rx: Receiver<LogEvent>,
    mode: Arc<AtomicU32>,
    servo_done: Arc<AtomicBool>,
}

fn run_threads(
    opts: DaemonOptions,
    source: Box<dyn PlanSource>,
    shutdown: Arc<AtomicBool>,
    names: ServiceNames,
    servo: Servo,
    initial_plan: Option<(u64, String)>,
    ch: Channels,
) -> Result<DaemonReport, DaemonError> {
    let Channels {
        cmd_tx,
        cmd_rx,
        reply_tx,
        reply_rx,
        retire_tx,
        retire_rx,
        log_tx,
        log_rx,
        mode,
        servo_done,
    } = ch;
    // systemd (`Type=notify`): the servo's heartbeat and status numbers for the notifier.
    let pulse = Arc::new(ServicePulse::default());
    let loop_cfg = LoopConfig {
        pulse: pulse.clone(),
        rt: opts.config.rt.clone(),
        period_ns: ((opts.config.servo.period_s() / opts.speed.max(1e-3)) * 1e9).round() as u64,
        status_every: opts.config.servo.status_every_cycles as u64,
        exit_when_finished: opts.exit_when_finished,
    };
    let servo_names = names.clone();
    let rc = &opts.config.record;
    let recorder = if rc.enabled {
        Some(Recorder::start(&rc.path, rc.ring_capacity, servo_done.clone())?)
    } else {
        None
    };
    let ring = recorder.as_ref().map(Recorder::ring);
    let (sd, md, sh) = (servo_done.clone(), mode.clone(), shutdown.clone());
    let servo_thread = std::thread::Builder::new()
        .name("orbitrig-servo".into())
        .spawn(move || {
            let r = servo_loop(
                servo,
                &servo_names,
                &loop_cfg,
                &cmd_rx,
                &reply_tx,
                &retire_tx,
                &log_tx,
                &md,
                &sh,
                ring.as_deref(),
            );
            sd.store(true, Ordering::SeqCst);
            r
        })
        .map_err(|e| DaemonError::Thread(e.to_string()))?;
    let (sd, md, sh, cp) = (servo_done.clone(), mode.clone(), shutdown.clone(), pulse.clone());
    let autostart = opts.autostart;
    let control_thread = std::thread::Builder::new()
        .name("orbitrig-planner".into())
        .spawn(move || {
            control_loop(
                source,
                &names,
                initial_plan,
                autostart,
                &cmd_tx,
                &reply_rx,
                &retire_rx,
                &md,
                &sd,
                &sh,
                &cp,
            )
        })
        .map_err(|e| DaemonError::Thread(e.to_string()))?;

    // Logger: until the servo thread has ended and the queue is drained; between events
    // it tells systemd about readiness, the servo's liveness and its status.
    let mut notifier = Notifier::from_env(monotonic_ns());
    let mut throttle = LogThrottle::new(1_000_000_000);
    loop {
        let m = ServoMode::from_u32(mode.load(Ordering::Relaxed)).unwrap_or(ServoMode::Fault);
        notifier.tick(monotonic_ns(), &pulse, m, shutdown.load(Ordering::Relaxed));
        match log_rx.recv_timeout(Duration::from_millis(50)) {
            Ok(e) => log_event(e, &mut throttle),
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => break,
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => {}
        }
    }
    // A stop from rest ends the servo within a cycle, maybe before the loop above saw it.
    notifier.tick(
        monotonic_ns(),
        &pulse,
        ServoMode::from_u32(mode.load(Ordering::Relaxed)).unwrap_or(ServoMode::Fault),
        shutdown.load(Ordering::Relaxed),
    );
    let report = servo_thread.join().map_err(|_| DaemonError::Thread("servo thread panicked".into()));
    if let Some(r) = recorder {
        let o = r.finish();
        tracing::info!(
            file = %o.path.display(),
            written = o.written,
            dropped_ring_full = o.dropped_full,
            lost_to_io = o.lost_to_io,
            "per-cycle record closed"
        );
    }
    let report = report??;
    if let Err(e) =
        control_thread.join().map_err(|_| DaemonError::Thread("planner thread panicked".into()))?
    {
        tracing::warn!("control service: {e}");
    }
    Ok(report)
}

struct LoopConfig {
    pulse: Arc<ServicePulse>,
    rt: super::config::RtConfig,
    period_ns: u64,
    status_every: u64,
    exit_when_finished: bool,
}

fn servo_loop(
    mut servo: Servo,
    names: &ServiceNames,
    cfg: &LoopConfig,
    cmd_rx: &Receiver<ServoCommand>,
    reply_tx: &Sender<Reply>,
    retire_tx: &Sender<Box<ServoPlan>>,
    log_tx: &Sender<LogEvent>,
    mode: &AtomicU32,
    shutdown: &AtomicBool,
    record: Option<&RecordRing>,
) -> Result<DaemonReport, DaemonError> {
    let rt = setup_current_thread(&cfg.rt);
    let (node, cleaned) = orbitrig_ipc::ports::node(&format!("orbitrig-servo-{}", std::process::id()))?;
    let ports = DaemonPorts::open(&node, names)?;
    let _ = log_tx.try_send(LogEvent::Started { rt: rt.clone(), cleaned });
    let mut hist = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3)
        .map_err(|e| DaemonError::Thread(format!("histogram: {e}")))?;
    let mut sp = Setpoint::zeroed();
    let mut status = Status::zeroed();
    let (mut cycles, mut missed, mut last_warn_ns) = (0u64, 0u64, 0u64);
    let mut stop_sent = false;
    let mut started = false;
    let period = cfg.period_ns;
    let mut next = monotonic_ns() + period;
    // Deadlines the previous cycle overran: the servo advances the plan over them.
    let mut skipped = 0u64;
    loop {
        sleep_until_ns(next);
        let now = monotonic_ns();
        let lateness = now.saturating_sub(next);
        let _ = hist.record(lateness.max(1));
        cycles += 1;
        cfg.pulse.beat(cycles);
        while let Ok(cmd) = cmd_rx.try_recv() {
            let r = servo.command(cmd);
            let _ = reply_tx.try_send((r, servo.mode()));
        }
        // Every state drained is validated and counted, not only the newest.
        let mut latest: Option<State> = None;
        while let Ok(Some(s)) = ports.state.receive() {
            let st = *s.payload();
            servo.receive(now, &st);
            latest = Some(st);
        }
        let stopping = shutdown.load(Ordering::Relaxed);
        if stopping && !stop_sent {
            let _ = servo.command(ServoCommand::Stop);
            stop_sent = true;
        }
        let tick = Tick { deadline_ns: next, now_ns: now, skipped: std::mem::take(&mut skipped) };
        let sent = servo.step(tick, &[], &mut sp);
        if sent {
            let _ = ports.setpoint.send_copy(sp);
        }
        if let Some(ring) = record {
            let clock = CycleClock {
                cycle: cycles,
                wake_ns: now,
                lateness_ns: lateness,
                period_ns: period,
                missed_total: missed,
            };
            ring.push(CycleRecord::capture(clock, &servo, latest.as_ref(), &sp, sent));
        }
        while let Some(e) = servo.pop_event() {
            let _ = log_tx.try_send(LogEvent::Servo(e));
        }
        if let Some(p) = servo.take_retired() {
            // Dropped by the planner thread; if its queue is full, dropping here is the lesser evil.
            let _ = retire_tx.try_send(p);
        }
        let m = servo.mode();
        mode.store(m as u32, Ordering::Relaxed);
        started |= !servo.at_rest();
        let finished = cfg.exit_when_finished && started && servo.at_rest();
        if cycles % cfg.status_every == 0 || (stopping && servo.at_rest()) || finished {
            fill_status(&mut status, &servo, &hist, now, period, cycles, missed);
            cfg.pulse.publish(&status);
            let _ = ports.status.send_copy(status);
        }
        if (stopping && servo.at_rest()) || finished {
            break;
        }
        next += period;
        let end = monotonic_ns();
        if end > next {
            // Overrun: skip the deadlines already past, keeping the phase.
            let behind = (end - next) / period + 1;
            missed += behind;
            skipped = behind;
            next += behind * period;
            if end.saturating_sub(last_warn_ns) >= 1_000_000_000 {
                last_warn_ns = end;
                let _ = log_tx.try_send(LogEvent::Overrun { missed_total: missed, lateness_ns: lateness });
            }
        }
    }
    let q = |p: f64| hist.value_at_quantile(p);
    Ok(DaemonReport {
        rt,
        counters: servo.counters(),
        cycles,
        missed_cycles: missed,
        lateness_ns: [q(0.5), q(0.99), q(0.999), hist.max()],
        period_ns: period,
        final_mode: servo.mode(),
        plan_time_s: servo.plan_time_s(),
        dead_nodes_cleaned: cleaned,
        lateness_histogram: hist,
        round_trip_ns: round_trip_quantiles(servo.round_trip()),
    })
}

fn fill_status(
    s: &mut Status,
    servo: &Servo,
    hist: &Histogram<u64>,
    now: u64,
    period: u64,
    cycles: u64,
    missed: u64,
) {
    let c = servo.counters();
    s.sequence += 1;
    s.state = servo.mode() as u32;
    s.time_ns = now;
    s.plan_id = servo.plan().map_or(0, |p| p.id);
    s.plan_time_s = servo.plan().map_or(0.0, |p| servo.plan_time_s() - p.track.start_s());
    s.plan_duration_s = servo.plan().map_or(0.0, |p| p.duration_s());
    s.period_ns = period;
    s.lateness_p50_ns = hist.value_at_quantile(0.5);
    s.lateness_p99_ns = hist.value_at_quantile(0.99);
    s.lateness_max_ns = hist.max();
    s.cycles = cycles;
    s.missed_cycles = missed;
    s.ft_excursions = c.monitors.ft_excursions;
    s.tracking_excursions = c.monitors.tracking_excursions;
    s.stale_events = c.monitors.stale_events;
    s.limit_rejections = c.limit_rejections;
    s.rejected_states = c.rejected_states;
    s.stale_alarm_cycle = c.fault_cycles.stale_alarm;
    s.stale_last_state_cycle = c.fault_cycles.stale_last_state;
    s.ft_first_excursion_cycle = c.fault_cycles.ft_first_excursion;
    s.ft_reaction_cycle = c.fault_cycles.ft_reaction;
    s.resume_plan_time_s = match (servo.plan(), servo.resume_time_s()) {
        (Some(p), Some(t)) => t - p.track.start_s(),
        _ => -1.0,
    };
    let (link, age_ns) = servo.bridge_link(now);
    let bridge = servo.bridge();
    s.bridge_link = link;
    s.bridge_flags = bridge.flags;
    s.bridge_state_age_ns = age_ns;
    [s.round_trip_p50_ns, s.round_trip_p99_ns, s.round_trip_max_ns] =
        round_trip_quantiles(servo.round_trip());
    s.bridge_disabled_stops = c.bridge_disabled_stops;
    s.ft_suspended_cycles = c.ft_suspended_cycles;
    s.bridge_peer_late_packets = bridge.peer_late_packets;
    s.bridge_rejected_inputs = bridge.rejected_inputs;
    s.daemon_pid = std::process::id();
}

/// p50, p99 and max of the round trips (ns); zeros before the first.
fn round_trip_quantiles(h: &Histogram<u64>) -> [u64; 3] {
    if h.is_empty() { [0; 3] } else { [h.value_at_quantile(0.5), h.value_at_quantile(0.99), h.max()] }
}

/// Sends a command to the servo and waits (off the servo thread) for its answer: the
/// servo's state right after the command, or why it refused.
fn ask(
    cmd_tx: &Sender<ServoCommand>,
    reply_rx: &Receiver<Reply>,
    cmd: ServoCommand,
) -> Result<ServoMode, String> {
    // A reply that arrived after an earlier timeout belongs to that command, not this one.
    while reply_rx.try_recv().is_ok() {}
    cmd_tx.send_timeout(cmd, Duration::from_secs(1)).map_err(|_| "servo not responding".to_string())?;
    match reply_rx.recv_timeout(Duration::from_secs(1)) {
        Ok((r, mode)) => r.map(|()| mode).map_err(|e| e.to_string()),
        Err(_) => Err("servo not responding".to_string()),
    }
}

/// How long an automatic start (`serve --start`, the demo) waits for the bridge's first
/// valid F/T reading: a bridge tares its sensor with the robot at rest, before the motion.
const AUTOSTART_FT_WAIT: Duration = Duration::from_secs(5);

fn control_loop(
    mut source: Box<dyn PlanSource>,
    names: &ServiceNames,
    initial_plan: Option<(u64, String)>,
    autostart: bool,
    cmd_tx: &Sender<ServoCommand>,
    reply_rx: &Receiver<Reply>,
    retire_rx: &Receiver<Box<ServoPlan>>,
    mode: &AtomicU32,
    servo_done: &AtomicBool,
    shutdown: &AtomicBool,
    pulse: &ServicePulse,
) -> Result<(), String> {
    let mut pending_start = false;
    if let Some((id, label)) = initial_plan {
        pulse.set_plan_label(id, &label);
        pending_start = autostart;
    }
    // From the first state without a valid F/T reading, the automatic start waits
    // `AUTOSTART_FT_WAIT` for one, then starts without (γ_M suspended until the bridge has one).
    let mut ft_wait_until: Option<std::time::Instant> = None;
    let (node, _) = orbitrig_ipc::ports::node(&format!("orbitrig-control-{}", std::process::id()))
        .map_err(|e| e.to_string())?;
    let server = ControlServer::open(&node, names).map_err(|e| e.to_string())?;
    pulse.set_control_up();
    let mode_now = || ServoMode::from_u32(mode.load(Ordering::Relaxed)).unwrap_or(ServoMode::Fault);
    while !servo_done.load(Ordering::SeqCst) {
        while retire_rx.try_recv().is_ok() {}
        if pending_start && !shutdown.load(Ordering::Relaxed) {
            let no_ft = CommandError::FtNotValid.to_string();
            match ask(cmd_tx, reply_rx, ServoCommand::StartWithFt) {
                Ok(_) => pending_start = false,
                Err(e)
                    if e == no_ft
                        && *ft_wait_until
                            .get_or_insert_with(|| std::time::Instant::now() + AUTOSTART_FT_WAIT)
                            <= std::time::Instant::now() =>
                {
                    tracing::warn!(
                        "autostart without a valid F/T reading after {AUTOSTART_FT_WAIT:?}: the gamma_M check (Eq. 9) is suspended until the bridge has one"
                    );
                    if let Err(e) = ask(cmd_tx, reply_rx, ServoCommand::Start) {
                        tracing::warn!("autostart: {e}");
                    }
                    pending_start = false;
                }
                Err(e) if e == CommandError::NoState.to_string() || e == no_ft => {}
                Err(e) => {
                    tracing::warn!("autostart: {e}");
                    pending_start = false;
                }
            }
        }
        while let Ok(Some(req)) = server.control.receive() {
            let outcome = match ControlCommand::from_u32(req.command) {
                _ if req.abi_version != orbitrig_ipc::ABI_VERSION => Err("foreign ABI version".to_string()),
                None => Err(format!("unknown command {}", req.command)),
                Some(ControlCommand::Status) => Ok(mode_now()),
                Some(ControlCommand::LoadPlan) => {
                    let arg = read_text(&req.argument).to_string();
                    tracing::info!(plan = %arg, "planning on request");
                    match source.load(&arg) {
                        Ok(p) => {
                            let (id, label) = (p.id, p.label.clone());
                            let r = ask(cmd_tx, reply_rx, ServoCommand::Load(Box::new(p)));
                            if r.is_ok() {
                                pulse.set_plan_label(id, &label);
                            }
                            r
                        }
                        Err(e) => Err(e.to_string()),
                    }
                }
                Some(ControlCommand::Start) => ask(cmd_tx, reply_rx, ServoCommand::Start),
                Some(ControlCommand::Pause) => ask(cmd_tx, reply_rx, ServoCommand::Pause),
                Some(ControlCommand::Resume) => ask(cmd_tx, reply_rx, ServoCommand::Resume),
                Some(ControlCommand::Stop) => ask(cmd_tx, reply_rx, ServoCommand::Stop),
                Some(ControlCommand::Reset) => ask(cmd_tx, reply_rx, ServoCommand::Reset),
            };
            let resp = match &outcome {
                Ok(m) => ControlResponse::new(ControlResult::Ok, *m, m.name()),
                Err(e) => {
                    // The reply has room for CONTROL_MESSAGE_LEN bytes; the log keeps it whole.
                    tracing::warn!(command = req.command, "control request rejected: {e}");
                    let text = cut_at_word(e, orbitrig_ipc::messages::CONTROL_MESSAGE_LEN);
                    ControlResponse::new(ControlResult::Rejected, mode_now(), &text)
                }
            };
            if let Err(e) = req.send_copy(resp) {
                tracing::warn!("control reply lost: {e:?}");
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(())
}
