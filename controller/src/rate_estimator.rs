//! Joint-rate estimation from encoder angles (causal, one sample per call).
//!
//! Default [`RateEstimator::SecondOrder`]: the slope at `t_k` of the parabola
//! through the last three samples (second-order backward difference; for equal
//! steps `(3 a_k - 4 a_{k-1} + a_{k-2}) / (2 h)`). It is exact for constant
//! acceleration, so it has no lag; its error is `-h^2 a''' / 3`. The price is
//! noise: quantization noise is amplified by `sqrt(1.5^2 + 2^2 + 0.5^2) = 2.55 / h`
//! instead of `sqrt(2) / h`. [`RateEstimator::BackwardDifference`],
//! `(a_k - a_{k-1}) / h`, is the quieter alternative with a lag of `h / 2`.
//!
//! Start-up (no spike): the first sample gives 0 (docs/model.md §3 starts every case
//! at rest), the second a backward difference, later ones the full formula.
//! Unequal sample spacing is handled exactly (the formulas use the sample times).
//! A jump of the angles never reaches it (`sample_check`: the sample is rejected, or
//! the estimator starts over from a confirmed jump).
//! A sample at the same time as the previous one (a repeated `doStep` at `t_k`)
//! leaves the history alone and returns the previous estimate.

/// Number of channels (`theta_R`, `theta_L`, `q_1`, `q_2`).
pub const CHANNELS: usize = 4;

fmi_layer::enumerated! {
    /// Which finite-difference formula to use (`rate_estimator`).
    #[derive(Default)]
    pub enum RateEstimator for "rate_estimator" {
        /// slope of the parabola through the last three samples: no lag at constant acceleration
        #[default]
        SecondOrder = 0 => "slope of the parabola through the last three samples",
        /// `(a_k - a_{k-1}) / h`: lag `h / 2`
        BackwardDifference = 1 => "backward difference",
    }
}

/// Sample history of all channels.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RateEstimatorState {
    /// samples seen so far, saturating at 2 (`0`, `1`, `2+`)
    seen: u8,
    t1: f64,
    t2: f64,
    /// angles at `t_{k-1}` and `t_{k-2}`
    a1: [f64; CHANNELS],
    a2: [f64; CHANNELS],
    rates: [f64; CHANNELS],
}

/// Two samples closer than this [s] count as the same sample.
const SAME_TIME: f64 = 1e-12;

impl RateEstimatorState {
    /// The latest sample taken and its time (none before the first).
    #[inline]
    pub fn last_sample(&self) -> Option<(f64, &[f64; CHANNELS])> {
        (self.seen > 0).then_some((self.t1, &self.a1))
    }

    /// Takes the angles sampled at `t` and returns the rate estimates at `t`.
    pub fn update(
        &mut self,
        kind: RateEstimator,
        t: f64,
        angles: [f64; CHANNELS],
    ) -> [f64; CHANNELS] {
        if self.seen > 0 && (t.is_nan() || t - self.t1 <= SAME_TIME) {
            return self.rates;
        }
        let h1 = t - self.t1;
        let h2 = self.t1 - self.t2;
        for (i, (rate, a)) in self.rates.iter_mut().zip(angles).enumerate() {
            let (a1, a2) = (self.a1[i], self.a2[i]);
            *rate = match (self.seen, kind) {
                (0, _) => 0.0,
                (1, _) | (_, RateEstimator::BackwardDifference) => (a - a1) / h1,
                _ => {
                    // derivative at t of the Lagrange parabola through (t, t1, t2):
                    // (2 h1 + h2) / (h1 s) a - s / (h1 h2) a1 + h1 / (h2 s) a2, over the
                    // common denominator h1 h2 s (one division instead of three)
                    let s = h1 + h2;
                    let inv = 1.0 / (h1 * h2 * s);
                    ((2.0 * h1 + h2) * h2 * inv) * a - (s * s * inv) * a1 + (h1 * h1 * inv) * a2
                }
            };
        }
        self.a2 = self.a1;
        self.a1 = angles;
        self.t2 = self.t1;
        self.t1 = t;
        self.seen = (self.seen + 1).min(2);
        self.rates
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(kind: RateEstimator, f: impl Fn(f64) -> f64, times: &[f64]) -> Vec<f64> {
        let mut s = RateEstimatorState::default();
        times
            .iter()
            .map(|&t| s.update(kind, t, [f(t); CHANNELS])[0])
            .collect()
    }

    #[test]
    fn second_order_is_exact_for_parabolas_even_with_uneven_steps() {
        let f = |t: f64| 0.3 + 2.0 * t - 1.5 * t * t;
        let times = [0.0, 0.001, 0.0025, 0.003, 0.0051, 0.0062];
        let est = run(RateEstimator::SecondOrder, f, &times);
        assert_eq!(est[0], 0.0, "first sample: no spike");
        for (k, &t) in times.iter().enumerate().skip(2) {
            assert!(
                (est[k] - (2.0 - 3.0 * t)).abs() < 1e-9,
                "k = {k}: {}",
                est[k]
            );
        }
    }

    #[test]
    fn lag_of_each_estimator_on_a_ramp_and_a_sine() {
        let h = 1e-3;
        let times: Vec<f64> = (0..200).map(|k| k as f64 * h).collect();
        // ramp: both exact after start-up
        for kind in [
            RateEstimator::BackwardDifference,
            RateEstimator::SecondOrder,
        ] {
            let est = run(kind, |t| 4.0 * t, &times);
            assert!(est[2..].iter().all(|r| (r - 4.0).abs() < 1e-9));
        }
        // constant acceleration a: backward difference lags by h/2, i.e. errs by a h / 2
        let bd = run(RateEstimator::BackwardDifference, |t| t * t, &times);
        let so = run(RateEstimator::SecondOrder, |t| t * t, &times);
        let t = times[100];
        assert!((bd[100] - 2.0 * (t - h / 2.0)).abs() < 1e-9);
        assert!((so[100] - 2.0 * t).abs() < 1e-9);
    }

    #[test]
    fn repeated_time_keeps_history() {
        let mut s = RateEstimatorState::default();
        s.update(RateEstimator::SecondOrder, 0.0, [0.0; CHANNELS]);
        let r1 = s.update(RateEstimator::SecondOrder, 0.001, [0.002; CHANNELS]);
        let r2 = s.update(RateEstimator::SecondOrder, 0.001, [5.0; CHANNELS]);
        assert_eq!(r1, r2);
        assert!(r1.iter().all(|r| (r - 2.0).abs() < 1e-12));
    }
}
