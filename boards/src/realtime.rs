//! Wall-clock pacing of communication steps.
//!
//! The first paced step anchors simulated time to the wall clock. Step `[t_k, t_k+h)`
//! owns the wall-clock slot `[T(t_k), T(t_k) + h)` with `T(t) = T_anchor + (t - t_anchor)`:
//! `start` waits until `T(t_k)` (sleeping, then spinning the last
//! [`SPIN_MARGIN`] for precision), so the step's command goes out at its time;
//! `finish` checks the step ended within its slot. A step that ends after its slot is
//! an overrun: it is counted and the clock re-anchored at that moment (the schedule
//! slips instead of firing a burst of late steps back to back to catch up).

use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// The last part of a wait is spent spinning, not sleeping: a sleep overshoots
/// by the kernel's timer slack (about 50 us) plus scheduling latency.
pub const SPIN_MARGIN: Duration = Duration::from_micros(150);

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
/// Paces steps against the wall clock: one slot of length `h` per step, anchored at the first.
pub struct Pacer {
    /// wall clock and simulated time of the anchor; not part of an FMU state (a
    /// restored instance re-anchors at its next step)
    #[serde(skip)]
    anchor: Option<(Instant, f64)>,
    overruns: u64,
    /// how late the last step started after its slot opened
    #[serde(skip)]
    last_start_lateness: Duration,
}

/// Where one step stands against its slot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slot {
    /// when the step may start
    pub opens: Instant,
    /// when the step must be done
    pub closes: Instant,
}

fn after(base: Instant, seconds: f64) -> Instant {
    if seconds >= 0.0 {
        Duration::try_from_secs_f64(seconds)
            .ok()
            .and_then(|d| base.checked_add(d))
            .unwrap_or(base)
    } else {
        Duration::try_from_secs_f64(-seconds)
            .ok()
            .and_then(|d| base.checked_sub(d))
            .unwrap_or(base)
    }
}

/// Waits until `target`: sleeps until [`SPIN_MARGIN`] before it, then spins.
pub fn wait_until(target: Instant) {
    loop {
        let now = Instant::now();
        if now >= target {
            return;
        }
        let left = target - now;
        if left > SPIN_MARGIN {
            std::thread::sleep(left - SPIN_MARGIN);
        } else {
            std::hint::spin_loop();
        }
    }
}

impl Pacer {
    /// The slot of the step `[t, t + h)`, anchoring the clock at the first step.
    fn slot(&mut self, t: f64, h: f64) -> Slot {
        let (base, t0) = *self.anchor.get_or_insert((Instant::now(), t));
        Slot {
            opens: after(base, t - t0),
            closes: after(base, t + h - t0),
        }
    }

    /// Waits until the step's slot opens and returns the slot.
    pub fn start(&mut self, t: f64, h: f64) -> Slot {
        let slot = self.slot(t, h);
        wait_until(slot.opens);
        self.last_start_lateness = Instant::now().saturating_duration_since(slot.opens);
        slot
    }

    /// After the step: `Some(by how much)` if it overran its slot (counted, and
    /// the clock re-anchored at `t + h` = now).
    pub fn finish(&mut self, slot: Slot, t_end: f64) -> Option<Duration> {
        let now = Instant::now();
        if now <= slot.closes {
            return None;
        }
        self.overruns += 1;
        self.anchor = Some((now, t_end));
        Some(now - slot.closes)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paces_steps_to_the_wall_clock() {
        let mut p = Pacer::default();
        let h = 2e-3;
        let t0 = Instant::now();
        for k in 0..20 {
            let t = 10.0 + k as f64 * h;
            let slot = p.start(t, h);
            assert!(p.finish(slot, t + h).is_none());
        }
        // 20 steps: the 20th starts at 19 h after the first
        let took = t0.elapsed().as_secs_f64();
        assert!(took >= 19.0 * h, "{took}");
        assert!(took < 19.0 * h + 0.02, "{took}");
        assert_eq!(p.overruns(), 0);
        assert!(p.last_start_lateness() < Duration::from_millis(5));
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
        // the next step is on time again: no burst, no second overrun
        let before = Instant::now();
        let slot = p.start(h, h);
        assert!(before.elapsed() < Duration::from_micros(500));
        assert!(p.finish(slot, 2.0 * h).is_none());
        assert_eq!(p.overruns(), 1);
    }
}
