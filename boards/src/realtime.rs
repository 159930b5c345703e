//! Wall-clock pacing of periodic work, and the real-time treatment of the thread
//! that does it.
//!
//! Pacing: the first paced step anchors simulated time to the monotonic clock. Step
//! `[t_k, t_k+h)` owns the wall-clock slot `[T(t_k), T(t_k) + h)` with
//! `T(t) = T_anchor + (t - t_anchor)`: [`Pacer::start`] waits until `T(t_k)` with an
//! absolute-time sleep (`clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`: deadlines
//! do not accumulate the wake-up errors of relative sleeps) to [`RtRequest::spin`]
//! before it, then spins, so the step's command goes out at its time; [`Pacer::finish`]
//! checks the step ended within its slot. A step that ends after its slot is an
//! overrun: it is counted and the clock re-anchored at that moment (the schedule
//! slips instead of firing a burst of late steps back to back to catch up).
//!
//! Real time ([`make_current_thread_realtime`]): `SCHED_FIFO` at a priority, the
//! process's memory locked (`mlockall`), optionally the thread pinned to one CPU.
//! Each is best effort: what the process may not do is reported back (for the
//! caller to log once), and the work carries on with what it has.
//!
//! Nothing here allocates or does I/O on the periodic path ([`Pacer::start`],
//! [`Pacer::finish`], [`wait_until`]).

use serde::{Deserialize, Serialize};
use std::time::Duration;

/// The default [`RtRequest::spin`]: the last part of a wait is spent spinning, not
/// sleeping, because a wake-up comes late by the timer slack (50 µs for a normal
/// thread, none under `SCHED_FIFO`) plus the scheduling latency — on an idle
/// virtual CPU the host's too: measured on the 2-vCPU VM of hw-gateway/README.md,
/// an absolute-time sleep under `SCHED_FIFO` woke 40 µs late at the median, 84 µs
/// at p99 and 0.5 ms at p99.9.
pub const DEFAULT_SPIN: Duration = Duration::from_micros(250);

/// A point of the monotonic clock (`CLOCK_MONOTONIC` on unix): the time since its
/// origin. Unlike `std::time::Instant` it can be handed to `clock_nanosleep`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct Mono(Duration);

impl Mono {
    /// Now.
    #[cfg(unix)]
    pub fn now() -> Self {
        use nix::time::{clock_gettime, ClockId};
        // CLOCK_MONOTONIC cannot fail on Linux; zero keeps the type total
        let ts = clock_gettime(ClockId::CLOCK_MONOTONIC)
            .unwrap_or_else(|_| nix::sys::time::TimeSpec::new(0, 0));
        let secs = u64::try_from(ts.tv_sec()).unwrap_or(0);
        let nanos = u32::try_from(ts.tv_nsec()).unwrap_or(0);
        Self(Duration::new(secs, nanos))
    }

    /// Now.
    #[cfg(not(unix))]
    pub fn now() -> Self {
        static ORIGIN: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
        Self(ORIGIN.get_or_init(std::time::Instant::now).elapsed())
    }

    /// How long after `earlier` this is (zero if it is not after it).
    pub fn since(self, earlier: Self) -> Duration {
        self.0.saturating_sub(earlier.0)
    }

    /// `seconds` later (earlier if negative), saturating at the clock's origin.
    pub fn offset(self, seconds: f64) -> Self {
        let d = Duration::try_from_secs_f64(seconds.abs()).unwrap_or(Duration::MAX);
        if seconds >= 0.0 {
            Self(self.0.checked_add(d).unwrap_or(Duration::MAX))
        } else {
            Self(self.0.saturating_sub(d))
        }
    }

    /// `d` later.
    pub fn plus(self, d: Duration) -> Self {
        Self(self.0.checked_add(d).unwrap_or(Duration::MAX))
    }

    /// `d` earlier, saturating at the clock's origin.
    pub fn minus(self, d: Duration) -> Self {
        Self(self.0.saturating_sub(d))
    }
}

/// Sleeps until `target` (or returns at once if it has passed): an absolute
/// deadline, so a wake-up interrupted by a signal sleeps on to the same instant.
#[cfg(unix)]
pub fn sleep_until(target: Mono) {
    use nix::errno::Errno;
    use nix::time::{clock_nanosleep, ClockId, ClockNanosleepFlags};
    let ts = nix::sys::time::TimeSpec::from(target.0);
    loop {
        match clock_nanosleep(
            ClockId::CLOCK_MONOTONIC,
            ClockNanosleepFlags::TIMER_ABSTIME,
            &ts,
        ) {
            Err(Errno::EINTR) => continue,
            // any other error (none is documented for valid arguments): fall
            // back to spinning in `wait_until`
            _ => return,
        }
    }
}

/// Sleeps until `target` (or returns at once if it has passed).
#[cfg(not(unix))]
pub fn sleep_until(target: Mono) {
    let left = target.since(Mono::now());
    if !left.is_zero() {
        std::thread::sleep(left);
    }
}

/// Waits until `target`: sleeps until `spin` before it, then spins.
pub fn wait_until(target: Mono, spin: Duration) {
    if target.since(Mono::now()) > spin {
        sleep_until(target.minus(spin));
    }
    while Mono::now() < target {
        std::hint::spin_loop();
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
/// Paces steps against the wall clock: one slot of length `h` per step, anchored at the first.
pub struct Pacer {
    /// the last part of the wait for a slot, spent spinning
    spin: Duration,
    /// wall clock and simulated time of the anchor; not part of an FMU state (a
    /// restored instance re-anchors at its next step)
    #[serde(skip)]
    anchor: Option<(Mono, f64)>,
    overruns: u64,
    /// how late the last step started after its slot opened
    #[serde(skip)]
    last_start_lateness: Duration,
}

/// Where one step stands against its slot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slot {
    /// when the step may start
    pub opens: Mono,
    /// when the step must be done
    pub closes: Mono,
}

impl Pacer {
    /// A pacer that spins the last `spin` of each wait for a slot.
    pub fn new(spin: Duration) -> Self {
        Self {
            spin,
            ..Self::default()
        }
    }

    /// The slot of the step `[t, t + h)`, anchoring the clock at the first step.
    pub fn slot(&mut self, t: f64, h: f64) -> Slot {
        let (base, t0) = *self.anchor.get_or_insert((Mono::now(), t));
        Slot {
            opens: base.offset(t - t0),
            closes: base.offset(t + h - t0),
        }
    }

    /// Waits until the step's slot opens and returns the slot.
    pub fn start(&mut self, t: f64, h: f64) -> Slot {
        let slot = self.slot(t, h);
        // never spin through most of a short step
        let spin = self.spin.min(Duration::from_secs_f64(h.max(0.0) / 2.0));
        wait_until(slot.opens, spin);
        self.last_start_lateness = Mono::now().since(slot.opens);
        slot
    }

    /// After the step: `Some(by how much)` if it overran its slot (counted, and
    /// the clock re-anchored at `t + h` = now).
    pub fn finish(&mut self, slot: Slot, t_end: f64) -> Option<Duration> {
        let now = Mono::now();
        if now <= slot.closes {
            return None;
        }
        self.overruns += 1;
        self.anchor = Some((now, t_end));
        Some(now.since(slot.closes))
    }

    /// The last part of each wait for a slot that is spent spinning.
    pub fn spin(&self) -> Duration {
        self.spin
    }

    /// Steps that ended after their slot closed, so far.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// How late the last step started after its slot opened.
    pub fn last_start_lateness(&self) -> Duration {
        self.last_start_lateness
    }
}

/// What a periodic thread asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RtRequest {
    /// `SCHED_FIFO` priority, 1..=99; 0 leaves the thread's scheduling (and the
    /// process's memory) alone
    pub priority: u8,
    /// pin the thread to this CPU
    pub cpu: Option<usize>,
    /// how long the thread busy-waits, instead of sleeping, before an event it
    /// expects at a known time (a slot opening, a reply, the host's next command);
    /// zero: it sleeps up to the event
    pub spin: Duration,
}

/// What [`make_current_thread_realtime`] obtained; `Err` says why not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtOutcome {
    /// `SCHED_FIFO` at the priority asked (`None`: not asked)
    pub fifo: Option<Result<(), String>>,
    /// the process's memory locked (`None`: not asked)
    pub memory_locked: Option<Result<(), String>>,
    /// pinned to the CPU asked (`None`: not asked)
    pub pinned: Option<Result<(), String>>,
    /// the CPUs kept out of their idle states (`None`: not asked)
    pub idle_states_off: Option<Result<(), String>>,
}

impl RtOutcome {
    /// One line: what was obtained, what not and why.
    pub fn describe(&self) -> String {
        let part = |name: &str, r: &Option<Result<(), String>>| match r {
            None => None,
            Some(Ok(())) => Some(format!("{name}: yes")),
            Some(Err(e)) => Some(format!("{name}: NO ({e})")),
        };
        let parts: Vec<String> = [
            part("SCHED_FIFO", &self.fifo),
            part("mlockall", &self.memory_locked),
            part("CPU pinning", &self.pinned),
            part("CPU idle states off", &self.idle_states_off),
        ]
        .into_iter()
        .flatten()
        .collect();
        if parts.is_empty() {
            "normal scheduling (rt_priority = 0)".into()
        } else {
            parts.join(", ")
        }
    }

    /// Whether anything asked for was refused.
    pub fn is_degraded(&self) -> bool {
        [
            &self.fifo,
            &self.memory_locked,
            &self.pinned,
            &self.idle_states_off,
        ]
        .iter()
        .any(|r| matches!(r, Some(Err(_))))
    }
}

/// Locks the process's memory once (`mlockall(MCL_CURRENT | MCL_FUTURE)`), so the
/// periodic path never waits for a page fault. Only where locking is unlimited
/// (root, or `RLIMIT_MEMLOCK` infinite): under a finite limit `MCL_FUTURE` would
/// make later allocations past the limit fail.
#[cfg(unix)]
pub fn lock_memory() -> Result<(), String> {
    static LOCKED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    LOCKED
        .get_or_init(|| {
            use nix::sys::mman::{mlockall, MlockAllFlags};
            use nix::sys::resource::{getrlimit, Resource, RLIM_INFINITY};
            let unlimited = nix::unistd::geteuid().is_root()
                || getrlimit(Resource::RLIMIT_MEMLOCK).is_ok_and(|(soft, _)| soft == RLIM_INFINITY);
            if !unlimited {
                return Err(
                    "not root and RLIMIT_MEMLOCK is finite (locking future allocations could make them fail)"
                        .into(),
                );
            }
            mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE)
                .map_err(|e| format!("mlockall: {e}"))
        })
        .clone()
}

/// Locking memory is not available here.
#[cfg(not(unix))]
pub fn lock_memory() -> Result<(), String> {
    Err("not supported on this platform".into())
}

/// Keeps every CPU out of its idle states for the rest of the process's life, by
/// holding a zero latency request open on `/dev/cpu_dma_latency` (Linux PM QoS; what
/// `cyclictest` does). A CPU waking from an idle state wakes late; on a virtual
/// machine an idle virtual CPU halts and waits for the host to run it again.
/// Costs power: the idle CPUs poll. Needs root.
#[cfg(target_os = "linux")]
pub fn keep_cpus_awake() -> Result<(), String> {
    use std::io::Write;
    static HELD: std::sync::OnceLock<Result<std::fs::File, String>> = std::sync::OnceLock::new();
    HELD.get_or_init(|| {
        let path = "/dev/cpu_dma_latency";
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| format!("{path}: {e}"))?;
        f.write_all(&0i32.to_ne_bytes())
            .map_err(|e| format!("{path}: {e}"))?;
        Ok(f)
    })
    .as_ref()
    .map(|_| ())
    .map_err(Clone::clone)
}

/// Keeping the CPUs out of their idle states is Linux only.
#[cfg(not(target_os = "linux"))]
pub fn keep_cpus_awake() -> Result<(), String> {
    Err("not supported on this platform".into())
}

#[cfg(unix)]
fn set_fifo(priority: u8) -> Result<(), String> {
    use thread_priority::unix::{
        set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy,
        ThreadSchedulePolicy,
    };
    use thread_priority::{ThreadPriority, ThreadPriorityValue};
    let value = ThreadPriorityValue::try_from(priority)?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| format!("{e:?} (needs root or CAP_SYS_NICE)"))
}

#[cfg(unix)]
fn pin(cpu: usize) -> Result<(), String> {
    use nix::sched::{sched_setaffinity, CpuSet};
    let mut set = CpuSet::new();
    set.set(cpu).map_err(|e| format!("CPU {cpu}: {e}"))?;
    sched_setaffinity(nix::unistd::Pid::from_raw(0), &set).map_err(|e| format!("CPU {cpu}: {e}"))
}

/// Gives the calling thread what `req` asks for: `SCHED_FIFO` at `req.priority`
/// (and the process's memory locked, see [`lock_memory`], and the CPUs kept awake,
/// see [`keep_cpus_awake`]) unless the priority is 0, and the CPU pinning if asked.
/// Best effort: refusals are in the outcome. The thread keeps its treatment for the
/// rest of its life (the memory lock and the awake CPUs: the process).
pub fn make_current_thread_realtime(req: &RtRequest) -> RtOutcome {
    #[cfg(unix)]
    {
        let asked = req.priority > 0;
        RtOutcome {
            fifo: asked.then(|| set_fifo(req.priority)),
            memory_locked: asked.then(lock_memory),
            pinned: req.cpu.map(pin),
            idle_states_off: asked.then(keep_cpus_awake),
        }
    }
    #[cfg(not(unix))]
    {
        let no = || Err("not supported on this platform".to_string());
        RtOutcome {
            fifo: (req.priority > 0).then(no),
            memory_locked: (req.priority > 0).then(no),
            pinned: req.cpu.map(|_| no()),
            idle_states_off: (req.priority > 0).then(keep_cpus_awake),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slots are where the schedule says, whatever the wake-ups did: the
    /// pacing is checked against the schedule, not against a timer.
    #[test]
    fn slots_follow_the_anchor_and_steps_start_after_their_slot_opens() {
        let mut p = Pacer::new(DEFAULT_SPIN);
        let h = 2e-3;
        let first = p.slot(10.0, h);
        for k in 0..20 {
            let t = 10.0 + f64::from(k) * h;
            let slot = p.start(t, h);
            // the start waits for the slot: it never begins early
            assert!(Mono::now() >= slot.opens);
            let want = first.opens.offset(f64::from(k) * h);
            let off = if slot.opens > want {
                slot.opens.since(want)
            } else {
                want.since(slot.opens)
            };
            // unless an overrun re-anchored the schedule, it is the anchor's
            if p.overruns() == 0 {
                assert!(off <= Duration::from_nanos(1), "step {k}: {off:?}");
            }
            p.finish(slot, t + h);
        }
    }

    #[test]
    fn an_overrun_is_counted_once_and_the_clock_slips() {
        let mut p = Pacer::default();
        let h = 1e-3;
        let slot = p.start(0.0, h);
        std::thread::sleep(Duration::from_millis(5));
        let late = p.finish(slot, h).expect("overrun");
        assert!(late >= Duration::from_millis(3));
        assert_eq!(p.overruns(), 1);
        // the next slot opens where the overrun ended: no burst of catch-up steps
        let ended = Mono::now();
        let next = p.slot(h, h);
        assert!(next.opens <= ended && ended.since(next.opens) < Duration::from_millis(5));
        assert_eq!(next.closes, next.opens.offset(h));
        assert_eq!(p.overruns(), 1);
    }

    #[test]
    fn the_monotonic_clock_moves_forward_and_offsets_round_trip() {
        let a = Mono::now();
        let b = Mono::now();
        assert!(b >= a);
        let c = a.offset(0.25);
        assert_eq!(c.since(a), Duration::from_millis(250));
        assert_eq!(c.offset(-0.25), a);
        assert_eq!(
            a.plus(Duration::from_micros(7))
                .minus(Duration::from_micros(7)),
            a
        );
        // a deadline that has passed returns at once
        wait_until(a, DEFAULT_SPIN);
        sleep_until(a);
    }

    #[test]
    fn asking_for_nothing_changes_nothing() {
        let o = make_current_thread_realtime(&RtRequest::default());
        assert_eq!(
            o,
            RtOutcome {
                fifo: None,
                memory_locked: None,
                pinned: None,
                idle_states_off: None,
            }
        );
        assert!(!o.is_degraded());
        assert!(o.describe().contains("normal scheduling"));
    }

    #[test]
    fn a_refusal_is_reported_not_fatal() {
        // no machine has CPU 100000
        let o = make_current_thread_realtime(&RtRequest {
            priority: 0,
            cpu: Some(100_000),
            spin: Duration::ZERO,
        });
        assert!(matches!(o.pinned, Some(Err(_))), "{o:?}");
        assert!(o.is_degraded());
        assert!(o.describe().contains("CPU pinning: NO"), "{}", o.describe());
    }
}
