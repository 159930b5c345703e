//! Which encoder samples the controller acts on. An angle that moves faster than
//! [`MAX_PLAUSIBLE_RATE`] since the last sample acted on has jumped rather than moved:
//! a master that feeds 0.0 to every input before the first real sample (fmpy's
//! `simulate_ssp`, docs/cosimulation.md §5), a glitch, or a wheel spinning far beyond
//! any motor's speed. Such a sample is not acted on: the torques are zero for it (at
//! rest, the start of every case, that costs nothing; a sliding wheel coasts). A jump
//! is real only when [`CONFIRMATIONS`] further samples agree with it (an encoder
//! re-homed): then odometry and the rate estimates start over from it, without
//! integrating or differencing the jump. The first reference is the sample of
//! initialization (the FMU's first sample, `Controller::prime`), so a first
//! `fmi2DoStep` that contradicts it is the suspect one.

use crate::rate_estimator::CHANNELS;

/// An angle that moves faster than this between two samples [rad/s] has jumped
/// rather than moved: no motor of the prototype turns a joint at a tenth of it
/// (wheels: about 60 rad/s at the motor's top speed through the 14:1 gear).
pub const MAX_PLAUSIBLE_RATE: f64 = 100.0;

/// Samples after a jump that must agree with it before it counts as real. Three: with
/// the boards between, fmpy's zeros reach the controller three times before the real
/// angles do (its own first inputs, then the gateway's counts of the plant's zero
/// outputs, once more through the encoders' default one-sample delay).
pub const CONFIRMATIONS: u8 = 3;

/// What to do with a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// it agrees with the last sample acted on: act on it
    Accept,
    /// it jumped: zero torques, nothing learnt from it
    Reject,
    /// the jump it agrees with is real: start sensing over from it, then act on it
    Restart,
}

/// A jump awaiting confirmation: its latest sample, its time and how many samples
/// agreed with it so far. The last sample acted on is the rate estimator's latest
/// (`RateEstimatorState::last_sample`), kept once, not twice.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct SampleCheck {
    candidate: Option<(f64, [f64; CHANNELS], u8)>,
}

/// `a` is within reach of `b` in `dt` (at least one step `h`, so a sample repeated at
/// the same time may differ by rounding, not by a jump).
#[inline]
fn agrees(a: &[f64; CHANNELS], (t_b, b): (f64, &[f64; CHANNELS]), t: f64, h: f64) -> bool {
    // one comparison of the largest move (NaN-free: the controller checks the sample first)
    let moved = (0..CHANNELS).fold(0.0f64, |m, i| m.max((a[i] - b[i]).abs()));
    moved <= MAX_PLAUSIBLE_RATE * (t - t_b).max(h)
}

impl SampleCheck {
    /// The verdict on the sample `angles` at `t`, for a step `h`, against `trusted`,
    /// the last sample acted on (none before the first: that one is acted on).
    #[inline]
    pub fn check(
        &mut self,
        trusted: Option<(f64, &[f64; CHANNELS])>,
        t: f64,
        h: f64,
        angles: &[f64; CHANNELS],
    ) -> Verdict {
        let Some(trusted) = trusted else {
            return Verdict::Accept;
        };
        if agrees(angles, trusted, t, h) {
            self.candidate = None;
            return Verdict::Accept;
        }
        match self.candidate {
            Some((t_c, c, n)) if agrees(angles, (t_c, &c), t, h) => {
                if n + 1 >= CONFIRMATIONS {
                    self.candidate = None;
                    Verdict::Restart
                } else {
                    self.candidate = Some((t, *angles, n + 1));
                    Verdict::Reject
                }
            }
            _ => {
                self.candidate = Some((t, *angles, 0));
                Verdict::Reject
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f64 = 1e-3;
    const REAL: [f64; CHANNELS] = [0.0, 0.0, 1.047, -1.571];

    /// The check with the last sample acted on kept beside it, as the rate
    /// estimator keeps it for the controller (a restart starts from the sample).
    #[derive(Default)]
    struct Tracked {
        check: SampleCheck,
        trusted: Option<(f64, [f64; CHANNELS])>,
    }

    impl Tracked {
        fn primed(t: f64, angles: [f64; CHANNELS]) -> Self {
            Self {
                check: SampleCheck::default(),
                trusted: Some((t, angles)),
            }
        }

        fn check(&mut self, t: f64, angles: [f64; CHANNELS]) -> Verdict {
            let trusted = self.trusted.as_ref().map(|(t, a)| (*t, a));
            let v = self.check.check(trusted, t, H, &angles);
            if v != Verdict::Reject {
                self.trusted = Some((t, angles));
            }
            v
        }
    }

    /// fmpy's first step: zeros, then the real angles, which agree with
    /// initialization's; with the boards between, the zeros come three times.
    #[test]
    fn zeros_before_the_first_real_sample_are_rejected() {
        for zeros in 1..=3 {
            let mut s = Tracked::primed(0.0, REAL);
            for k in 0..zeros {
                assert_eq!(s.check(k as f64 * H, [0.0; CHANNELS]), Verdict::Reject);
            }
            let t = zeros as f64 * H;
            assert_eq!(s.check(t, [0.001, 0.0, 1.047, -1.571]), Verdict::Accept);
            assert_eq!(s.check(t + H, [0.002, 0.0, 1.047, -1.571]), Verdict::Accept);
        }
    }

    /// A real jump (an encoder re-homed) is acted on from its fourth sample.
    #[test]
    fn a_jump_that_stays_restarts_after_its_confirmations() {
        let mut s = Tracked::primed(0.0, REAL);
        assert_eq!(s.check(0.0, REAL), Verdict::Accept);
        let moved = [5.0, 0.0, 1.047, -1.571];
        let verdicts: Vec<_> = (1..=5).map(|k| s.check(k as f64 * H, moved)).collect();
        assert_eq!(
            verdicts,
            [
                Verdict::Reject,
                Verdict::Reject,
                Verdict::Reject,
                Verdict::Restart,
                Verdict::Accept
            ]
        );
    }

    /// A wheel moving at 50 rad/s is motion; at 500 rad/s every sample is a jump.
    #[test]
    fn fast_motion_is_motion_and_a_spin_beyond_any_motor_is_not() {
        let mut s = Tracked::default();
        for k in 0..10 {
            let t = k as f64 * H;
            assert_eq!(s.check(t, [50.0 * t, 0.0, 1.0, -1.0]), Verdict::Accept);
        }
        let mut s = Tracked::default();
        assert_eq!(s.check(0.0, [0.0; CHANNELS]), Verdict::Accept);
        for k in 1..10 {
            let t = k as f64 * H;
            assert_eq!(s.check(t, [500.0 * t, 0.0, 0.0, 0.0]), Verdict::Reject);
        }
    }

    /// A sample acted on after some rejected ones is compared over the whole gap.
    #[test]
    fn the_reach_grows_with_the_time_since_the_trusted_sample() {
        let mut s = Tracked::primed(0.0, REAL);
        assert_eq!(s.check(H, [9.0; CHANNELS]), Verdict::Reject);
        // 0.15 rad in 2 ms is 75 rad/s: motion
        assert_eq!(
            s.check(2.0 * H, [0.15, 0.0, 1.047, -1.571]),
            Verdict::Accept
        );
    }
}
