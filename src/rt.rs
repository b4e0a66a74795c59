//! Real-time set-up of the calling thread, best effort: SCHED_FIFO at a priority,
//! `mlockall`, CPU affinity. Each request reports what was granted; a refusal (no
//! CAP_SYS_NICE, an RLIMIT_MEMLOCK too small, a CPU not present) is a warning for the
//! caller to log, never a failure. Also the one allocator setting of `orbitrig plan`
//! ([`one_malloc_arena`]).
//!
//! This is the one module that needs `unsafe`: these libc calls have no safe wrapper in
//! our dependencies. Each block states why it is sound.
#![allow(unsafe_code)]

use std::fmt;

/// Real-time set-up requests (all best effort).
#[derive(Debug, Clone, PartialEq)]
pub struct RtConfig {
    /// SCHED_FIFO priority of the servo thread, 1…99; 0 = do not ask.
    pub fifo_priority: i32,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`.
    pub lock_memory: bool,
    /// CPUs the servo thread may run on; empty = any.
    pub cpus: Vec<usize>,
}

/// The outcome of one request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Grant {
    /// Not requested.
    NotAsked,
    /// Granted.
    Granted,
    /// Refused, with the OS error.
    Refused(String),
}

impl fmt::Display for Grant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotAsked => write!(f, "not asked"),
            Self::Granted => write!(f, "granted"),
            Self::Refused(e) => write!(f, "refused ({e})"),
        }
    }
}

/// What the RT set-up obtained.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtReport {
    /// SCHED_FIFO at the configured priority.
    pub fifo: Grant,
    /// Requested priority.
    pub priority: i32,
    /// Memory locked.
    pub mlockall: Grant,
    /// CPU affinity.
    pub affinity: Grant,
}

impl RtReport {
    /// Whether anything asked for was refused.
    pub fn any_refused(&self) -> bool {
        [&self.fifo, &self.mlockall, &self.affinity].iter().any(|g| matches!(g, Grant::Refused(_)))
    }
}

impl fmt::Display for RtReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "SCHED_FIFO {}: {}; mlockall: {}; CPU affinity: {}",
            self.priority, self.fifo, self.mlockall, self.affinity
        )
    }
}

fn last_os_error() -> String {
    std::io::Error::last_os_error().to_string()
}

/// Puts the calling thread under SCHED_FIFO at `priority` (1..99); the OS error if refused.
pub fn fifo(priority: i32) -> Result<(), std::io::Error> {
    let param = libc::sched_param { sched_priority: priority };
    // SAFETY: `pthread_self()` is the calling thread, alive for the call; `param` is a valid,
    // initialised `sched_param` that outlives the call.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc == 0 { Ok(()) } else { Err(std::io::Error::from_raw_os_error(rc)) }
}

/// Lets every thread of the process allocate from glibc's main heap only (`M_ARENA_MAX`
/// = 1) instead of an arena per thread; `false` where it is not set (another C library).
///
/// For a short run whose threads hand their memory on to each other, as `orbitrig plan`'s:
/// the N_dis search's lanes free their rejected attempts, and the plan file is built on
/// the main thread. With an arena per thread none of that memory is reused across threads,
/// so each new buffer touches fresh pages (≈ 3.4 µs a page on this VM; about 500 of them
/// per run, BENCHMARKS.md). Call it before the process starts its threads: it applies to
/// arenas made afterwards. Not for the daemon, whose servo thread does not allocate.
pub fn one_malloc_arena() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: `mallopt` only sets one of malloc's parameters; M_ARENA_MAX takes any
        // positive count.
        unsafe { libc::mallopt(libc::M_ARENA_MAX, 1) == 1 }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

/// Applies `cfg` to the calling thread (priority, affinity) and the process (mlockall).
pub fn setup_current_thread(cfg: &RtConfig) -> RtReport {
    let fifo = if cfg.fifo_priority <= 0 {
        Grant::NotAsked
    } else {
        match fifo(cfg.fifo_priority) {
            Ok(()) => Grant::Granted,
            Err(e) => Grant::Refused(e.to_string()),
        }
    };
    let mlockall = if !cfg.lock_memory {
        Grant::NotAsked
    } else {
        // SAFETY: mlockall takes only flags and touches no memory of ours.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc == 0 { Grant::Granted } else { Grant::Refused(last_os_error()) }
    };
    let affinity = if cfg.cpus.is_empty() {
        Grant::NotAsked
    } else if let Some(&bad) = cfg.cpus.iter().find(|&&c| c >= libc::CPU_SETSIZE as usize) {
        Grant::Refused(format!("CPU {bad} beyond CPU_SETSIZE"))
    } else {
        // SAFETY: `cpu_set_t` is plain data for which all-zero is the empty set; CPU_SET is
        // given indices below CPU_SETSIZE (checked above); pid 0 is the calling thread and
        // the size passed is the set's own size.
        let rc = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            for &c in &cfg.cpus {
                libc::CPU_SET(c, &mut set);
            }
            libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &set)
        };
        if rc == 0 { Grant::Granted } else { Grant::Refused(last_os_error()) }
    };
    RtReport { fifo, priority: cfg.fifo_priority, mlockall, affinity }
}

/// `CLOCK_MONOTONIC` now (ns).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until the absolute `CLOCK_MONOTONIC` time `deadline_ns` (no drift: the caller
/// adds the period to the previous deadline, not to now). Retries after a signal.
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with
        // TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut())
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_asked_nothing_refused() {
        let r = setup_current_thread(&RtConfig { fifo_priority: 0, lock_memory: false, cpus: vec![] });
        assert_eq!((r.fifo, r.mlockall, r.affinity), (Grant::NotAsked, Grant::NotAsked, Grant::NotAsked));
    }

    #[test]
    fn absolute_sleep_never_wakes_early() {
        let start = monotonic_ns();
        for k in 1..=20u64 {
            let deadline = start + k * 200_000;
            sleep_until_ns(deadline);
            assert!(monotonic_ns() >= deadline);
        }
    }

    #[test]
    fn glibc_takes_the_one_arena_setting() {
        assert_eq!(one_malloc_arena(), cfg!(all(target_os = "linux", target_env = "gnu")));
        // Threads made afterwards still allocate and free as usual.
        let sums: Vec<usize> = (0..4)
            .map(|k| std::thread::spawn(move || (0..1000).map(|i| vec![i; k + 1].len()).sum()))
            .map(|h| h.join().unwrap())
            .collect();
        assert_eq!(sums, [1000, 2000, 3000, 4000]);
    }

    #[test]
    fn affinity_to_a_nonexistent_cpu_is_refused_not_fatal() {
        let r = setup_current_thread(&RtConfig { fifo_priority: 0, lock_memory: false, cpus: vec![100_000] });
        assert!(matches!(r.affinity, Grant::Refused(_)));
        assert!(r.any_refused());
    }
}
