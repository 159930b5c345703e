//! The prototype's boards, per joint, as docs/model.md §2 models them: the PWM
//! motor-controller board (torque command -> duty code), the current amplifiers
//! (duty code -> current -> torque, optionally with a first-order current lag), and
//! the encoder counter board (joint angle -> signed 32-bit count, delayed; count ->
//! unwrapped angle on the controller's side).
//!
//! Plain arithmetic, no I/O, no panics: the FMU's emulated mode and the board
//! emulator binary both use it, so the two cannot disagree.

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::f64::consts::TAU;

/// The joints in the order of every array here: right wheel, left wheel, joint 1,
/// joint 2; one link-protocol channel each.
pub const JOINTS: usize = nhwmm_protocol::CHANNELS;
/// One letter or digit per joint, in the order of [`JOINTS`], for variable names.
pub const JOINT_NAMES: [&str; JOINTS] = ["R", "L", "1", "2"];

/// The electrical and sensing constants of the boards (docs/model.md §2 defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoardConfig {
    /// motor torque constant [N.m/A]
    pub k_t: f64,
    /// gear ratios `[gear_w, gear_w, gear_1, gear_2]` (motor turns per joint turn)
    pub gear: [f64; JOINTS],
    /// encoder lines per motor turn (quadrature: 4 counts per line)
    pub encoder_lines: i32,
    /// PWM resolution: codes `-N..=N` with `N = 2^(pwm_bits-1) - 1`
    pub pwm_bits: i32,
    /// amplifier current limit [A]
    pub i_max: f64,
    /// amplifier current-loop bandwidth [rad/s]; 0 = ideal (no lag)
    pub amp_bandwidth: f64,
}

impl Default for BoardConfig {
    fn default() -> Self {
        Self {
            k_t: 0.0302,
            gear: [14.0, 14.0, 66.0, 43.0],
            encoder_lines: 500,
            pwm_bits: 11,
            i_max: 5.0,
            amp_bandwidth: 0.0,
        }
    }
}

impl BoardConfig {
    /// Rejects constants for which the formulas are meaningless.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("k_t", self.k_t),
            ("gear_w", self.gear[0]),
            ("gear_1", self.gear[2]),
            ("gear_2", self.gear[3]),
            ("i_max", self.i_max),
        ];
        for (name, x) in positive {
            // positive: at least the smallest normal double, the declared `min`
            if !(x.is_finite() && x >= f64::MIN_POSITIVE) {
                return Err(format!("{name} = {x} must be a positive number"));
            }
        }
        if !(self.amp_bandwidth.is_finite() && self.amp_bandwidth >= 0.0) {
            return Err(format!(
                "amp_bandwidth = {} must be >= 0 (0 = ideal amplifier)",
                self.amp_bandwidth
            ));
        }
        if self.encoder_lines < 1 {
            return Err(format!(
                "encoder_lines = {} must be at least 1",
                self.encoder_lines
            ));
        }
        if !(2..=16).contains(&self.pwm_bits) {
            return Err(format!(
                "pwm_bits = {} must lie in 2..=16 (duty codes travel as 16-bit integers)",
                self.pwm_bits
            ));
        }
        // each parameter may be finite while its products overflow
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            let limit = self.torque_limit(j);
            if !(limit.is_finite() && limit > 0.0) {
                return Err(format!(
                    "joint {name}: the torque at full duty k_t G i_max = {limit} is not a positive finite number: k_t, the gear ratio or i_max is too large or too small"
                ));
            }
            let per_rad = self.counts_per_rad(j);
            if !(per_rad.is_finite() && per_rad > 0.0 && (1.0 / per_rad).is_finite()) {
                return Err(format!(
                    "joint {name}: the encoder scale G 4 encoder_lines / (2 pi) = {per_rad} counts/rad is not a positive finite number: the gear ratio is too large or too small"
                ));
            }
        }
        Ok(())
    }

    /// The largest duty code, `N = 2^(pwm_bits-1) - 1` (1023 for 11 bits).
    pub fn duty_max(&self) -> i32 {
        let bits = self.pwm_bits.clamp(2, 16) as u32;
        (1i32 << (bits - 1)) - 1
    }

    /// Counts per joint radian: `G 4 encoder_lines / (2 pi)`.
    pub fn counts_per_rad(&self, joint: usize) -> f64 {
        self.gear_of(joint) * 4.0 * f64::from(self.encoder_lines) / TAU
    }

    fn gear_of(&self, joint: usize) -> f64 {
        self.gear.get(joint).copied().unwrap_or(1.0)
    }

    /// Joint torque per ampere of motor current, `k_t G`.
    pub fn torque_per_amp(&self, joint: usize) -> f64 {
        self.k_t * self.gear_of(joint)
    }

    /// The most torque the amplifier can deliver on `joint`, `k_t G i_max`.
    pub fn torque_limit(&self, joint: usize) -> f64 {
        self.torque_per_amp(joint) * self.i_max
    }

    /// PWM board: `duty = round(N clamp(i / i_max, -1, 1))` with `i = tau_cmd / (k_t G)`.
    /// Rounding is half away from zero (`f64::round`), so the map is odd:
    /// `duty(-tau) = -duty(tau)`. A NaN command gives duty 0.
    pub fn duty(&self, joint: usize, tau_cmd: f64) -> i32 {
        let current = tau_cmd / self.torque_per_amp(joint);
        let fraction = (current / self.i_max).clamp(-1.0, 1.0);
        if fraction.is_nan() {
            return 0;
        }
        (f64::from(self.duty_max()) * fraction).round() as i32
    }

    /// Amplifier current reference for a duty code, `i_max duty / N` (codes beyond
    /// `+-N` are clipped to `+-N`, as the amplifier saturates).
    pub fn current_of_duty(&self, duty: i32) -> f64 {
        let n = self.duty_max();
        self.i_max * f64::from(duty.clamp(-n, n)) / f64::from(n)
    }

    /// Torque an ideal amplifier delivers for a duty code, `k_t G i_max duty / N`.
    pub fn torque_of_duty(&self, joint: usize, duty: i32) -> f64 {
        self.torque_per_amp(joint) * self.current_of_duty(duty)
    }

    /// Encoder board: `count = floor(angle G 4 encoder_lines / (2 pi))` wrapped to a
    /// signed 32-bit integer, as the board's counter holds it.
    pub fn count(&self, joint: usize, angle: f64) -> i32 {
        wrap_to_i32((angle * self.counts_per_rad(joint)).floor())
    }

    /// Angle of an unwrapped count, `n 2 pi / (4 encoder_lines G)`.
    pub fn angle_of_count(&self, joint: usize, n: i64) -> f64 {
        n as f64 / self.counts_per_rad(joint)
    }
}

/// `x` (an integer-valued float) modulo 2^32, as a two's-complement i32. NaN gives 0;
/// beyond 2^53 the float has no units digit left and the result is whatever its
/// bits say, but never a panic.
pub fn wrap_to_i32(x: f64) -> i32 {
    if !x.is_finite() {
        return 0;
    }
    let m = x.rem_euclid(4_294_967_296.0); // in [0, 2^32)
    (m as u64 as u32) as i32
}

/// The controller side of a counter: accumulates the step-to-step increments of the
/// 32-bit count taken modulo 2^32 (as signed, in `[-2^31, 2^31)`), so the unwrapped
/// count stays continuous across the counter's wrap-around. The first count read
/// is taken as it is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Unwrapper {
    last: Option<i32>,
    total: i64,
}

impl Unwrapper {
    /// Takes the next 32-bit count and returns the unwrapped count.
    pub fn update(&mut self, count: i32) -> i64 {
        self.total = match self.last {
            None => i64::from(count),
            Some(last) => self.total.wrapping_add(i64::from(count.wrapping_sub(last))),
        };
        self.last = Some(count);
        self.total
    }

    /// The unwrapped count so far.
    pub fn total(&self) -> i64 {
        self.total
    }
}

/// The encoder board's transfer delay: the sample of `delay` communication steps
/// earlier, and the first sample while there is none that old yet.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleDelay {
    delay: usize,
    /// newest last; holds at most `delay + 1` samples
    samples: VecDeque<[i32; JOINTS]>,
}

impl Clone for SampleDelay {
    fn clone(&self) -> Self {
        Self {
            delay: self.delay,
            samples: self.samples.clone(),
        }
    }

    /// Reuses the queue's buffer (the FMI layer copies the model every step).
    fn clone_from(&mut self, source: &Self) {
        self.delay = source.delay;
        self.samples.clone_from(&source.samples);
    }
}

impl SampleDelay {
    /// A delay of `delay` communication steps (0: none).
    pub fn new(delay: usize) -> Self {
        Self {
            delay,
            samples: VecDeque::with_capacity(delay.saturating_add(1).min(1 << 16)),
        }
    }

    /// Takes this step's sample and returns the one `delay` steps old.
    pub fn push(&mut self, sample: [i32; JOINTS]) -> [i32; JOINTS] {
        // pop before push, so the queue never outgrows its capacity (no allocation)
        while self.samples.len() > self.delay {
            self.samples.pop_front();
        }
        self.samples.push_back(sample);
        // Until `delay + 1` samples exist, the front is the first sample ever taken.
        self.samples.front().copied().unwrap_or(sample)
    }
}

/// One amplifier's current loop: ideal (current = reference), or a first-order lag
/// `di/dt = w (i_ref - i)` with the reference held over the step. Since the plant
/// holds its torque input over a step, the current given out for the step is the
/// lag's exact average over it, and the state carried on is its value at the end.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Amplifier {
    /// current at the start of the next step [A]; the lag starts at rest
    current: f64,
}

impl Amplifier {
    /// The mean current over a step of length `h` with reference `i_ref`.
    pub fn step(&mut self, i_ref: f64, bandwidth: f64, h: f64) -> f64 {
        if bandwidth <= 0.0 || !h.is_finite() || h <= 0.0 {
            self.current = i_ref;
            return i_ref;
        }
        let x = bandwidth * h;
        let e = (-x).exp();
        let start = self.current;
        // mean of i_ref + (start - i_ref) e^{-w s} over s in [0, h]; -expm1(-x)/x -> 1 as x -> 0
        let mean_factor = if x > 1e-8 { -(-x).exp_m1() / x } else { 1.0 };
        let mean = i_ref + (start - i_ref) * mean_factor;
        self.current = i_ref + (start - i_ref) * e;
        mean
    }

    /// The current at the start of the next step [A].
    pub fn current(&self) -> f64 {
        self.current
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn cfg() -> BoardConfig {
        BoardConfig::default()
    }

    #[test]
    fn defaults_give_the_spec_torque_limits() {
        let c = cfg();
        assert_eq!(c.duty_max(), 1023);
        assert!((c.torque_limit(0) - 2.114).abs() < 1e-12);
        assert!((c.torque_limit(2) - 9.966).abs() < 1e-12);
        assert!((c.torque_limit(3) - 6.493).abs() < 1e-12);
        let mut c8 = c;
        c8.pwm_bits = 8;
        assert_eq!(c8.duty_max(), 127);
        c8.pwm_bits = 16;
        assert_eq!(c8.duty_max(), 32767);
    }

    #[test]
    fn duty_clips_at_plus_minus_n() {
        let c = cfg();
        for j in 0..JOINTS {
            let lim = c.torque_limit(j);
            assert_eq!(c.duty(j, lim), 1023);
            assert_eq!(c.duty(j, 10.0 * lim), 1023);
            assert_eq!(c.duty(j, 1e300), 1023);
            assert_eq!(c.duty(j, f64::INFINITY), 1023);
            assert_eq!(c.duty(j, -lim), -1023);
            assert_eq!(c.duty(j, -1e300), -1023);
            assert_eq!(c.duty(j, f64::NEG_INFINITY), -1023);
            assert_eq!(c.duty(j, f64::NAN), 0);
            // the delivered torque saturates at k_t G i_max
            assert!((c.torque_of_duty(j, c.duty(j, 5.0 * lim)) - lim).abs() < 1e-12);
            // codes beyond the range are clipped by the amplifier
            assert_eq!(c.torque_of_duty(j, 5000), c.torque_of_duty(j, 1023));
            assert_eq!(c.torque_of_duty(j, -5000), -c.torque_of_duty(j, 1023));
        }
    }

    #[test]
    fn duty_rounds_half_away_from_zero_and_is_odd() {
        let c = cfg();
        let per_code = c.torque_limit(0) / 1023.0; // torque of one duty code
                                                   // just below and above half a code
        assert_eq!(c.duty(0, 0.49 * per_code), 0);
        assert_eq!(c.duty(0, 0.51 * per_code), 1);
        assert_eq!(c.duty(0, -0.49 * per_code), 0);
        assert_eq!(c.duty(0, -0.51 * per_code), -1);
        assert_eq!(c.duty(0, 2.51 * per_code), 3);
        assert_eq!(c.duty(0, 2.49 * per_code), 2);
        // an exact half rounds away from zero, in both signs (duty(0.5 code) with i_max = N)
        let mut exact = c;
        exact.k_t = 1.0;
        exact.gear = [1.0; JOINTS];
        exact.i_max = 1023.0;
        assert_eq!(exact.duty(0, 0.5), 1);
        assert_eq!(exact.duty(0, -0.5), -1);
        assert_eq!(exact.duty(0, 1.5), 2);
        assert_eq!(exact.duty(0, -2.5), -3);
        for k in -3000..3000 {
            let tau = f64::from(k) * 0.0011;
            for j in 0..JOINTS {
                assert_eq!(c.duty(j, -tau), -c.duty(j, tau));
            }
        }
    }

    #[test]
    fn sign_conventions_positive_command_positive_code_positive_torque_positive_count() {
        let c = cfg();
        for j in 0..JOINTS {
            let d = c.duty(j, 0.5);
            assert!(d > 0);
            assert!(c.torque_of_duty(j, d) > 0.0);
            assert!(c.count(j, 0.01) > 0);
            assert!(c.count(j, -0.01) < 0);
            // a torque round trip is within half a code
            let tau = 0.37 * c.torque_limit(j);
            let back = c.torque_of_duty(j, c.duty(j, tau));
            assert!((back - tau).abs() <= 0.5 * c.torque_limit(j) / 1023.0 + 1e-15);
        }
    }

    #[test]
    fn count_is_floor_of_counts_per_rad() {
        let c = cfg();
        // wheel: 14 * 2000 counts per turn = 28000
        let per_count = TAU / 28000.0;
        assert_eq!(c.count(0, 0.0), 0);
        assert_eq!(c.count(0, 0.5 * per_count), 0);
        assert_eq!(c.count(0, 1.5 * per_count), 1);
        assert_eq!(c.count(0, -0.5 * per_count), -1); // floor, not truncation
        assert_eq!(c.count(0, -1.5 * per_count), -2);
        assert_eq!(c.count(0, 2.0 * PI), 28000);
        assert_eq!(c.count(2, 2.0 * PI), 132_000);
        assert_eq!(c.count(3, -2.0 * PI), -86_000);
    }

    #[test]
    fn count_wraps_at_plus_minus_2_pow_31() {
        let c = cfg();
        let per_count = TAU / 28000.0;
        let top = 2_147_483_647.0; // 2^31 - 1
        assert_eq!(c.count(0, (top + 0.5) * per_count), i32::MAX);
        assert_eq!(c.count(0, (top + 1.5) * per_count), i32::MIN);
        assert_eq!(c.count(0, (top + 2.5) * per_count), i32::MIN + 1);
        assert_eq!(c.count(0, (-2_147_483_648.0 + 0.5) * per_count), i32::MIN);
        assert_eq!(c.count(0, (-2_147_483_648.0 - 0.5) * per_count), i32::MAX);
        // a whole 2^32 counts later the counter reads the same
        assert_eq!(
            c.count(0, (1000.5 + 4_294_967_296.0) * per_count),
            c.count(0, 1000.5 * per_count)
        );
        assert_eq!(wrap_to_i32(f64::NAN), 0);
        assert_eq!(wrap_to_i32(f64::INFINITY), 0);
        assert_eq!(wrap_to_i32(4_294_967_295.0), -1);
        assert_eq!(wrap_to_i32(-1.0), -1);
        assert_eq!(wrap_to_i32(2_147_483_648.0), i32::MIN);
    }

    #[test]
    fn unwrapped_angle_is_continuous_across_the_wrap() {
        let c = cfg();
        let per_count = TAU / 28000.0;
        let mut u = Unwrapper::default();
        let start = 2_147_483_600.0;
        let mut previous: Option<f64> = None;
        for k in 0..100 {
            let true_counts = start + f64::from(k) + 0.5;
            let raw = c.count(0, true_counts * per_count);
            let n = u.update(raw);
            if k == 60 {
                assert!(raw < 0, "the raw count has wrapped");
            }
            assert_eq!(n, 2_147_483_600 + i64::from(k));
            let angle = c.angle_of_count(0, n);
            if let Some(p) = previous {
                assert!((angle - p - per_count).abs() < 1e-9);
            }
            previous = Some(angle);
        }
        // and backwards through -2^31
        let mut u = Unwrapper::default();
        assert_eq!(u.update(i32::MIN + 2), i64::from(i32::MIN) + 2);
        assert_eq!(u.update(i32::MIN), i64::from(i32::MIN));
        assert_eq!(u.update(i32::MAX), i64::from(i32::MIN) - 1);
        assert_eq!(u.update(i32::MAX - 10), i64::from(i32::MIN) - 11);
        // a jump of more than 2^31 counts in one step is read as the shorter way round
        let mut u = Unwrapper::default();
        u.update(0);
        assert_eq!(u.update(i32::MIN), i64::from(i32::MIN));
        assert_eq!(u.update(i32::MIN.wrapping_add(i32::MAX)), -1);
    }

    fn sample(x: i32) -> [i32; JOINTS] {
        [x, -x, 2 * x, 3 * x]
    }

    #[test]
    fn delay_of_zero_one_two_samples() {
        for delay in 0..=2usize {
            let mut d = SampleDelay::new(delay);
            for k in 0..10i32 {
                let out = d.push(sample(k + 100));
                let expect = (k - delay as i32).max(0) + 100;
                assert_eq!(out, sample(expect), "delay {delay}, step {k}");
            }
        }
        // a huge delay only keeps what it needs and never panics
        let mut d = SampleDelay::new(usize::MAX);
        assert_eq!(d.push(sample(1)), sample(1));
        assert_eq!(d.push(sample(2)), sample(1));
    }

    #[test]
    fn amplifier_lag_converges_and_is_exact_on_average() {
        let mut a = Amplifier::default();
        assert_eq!(a.step(2.0, 0.0, 1e-3), 2.0);
        let mut a = Amplifier::default();
        let w = 2.0 * PI * 100.0; // 100 Hz
        let h = 1e-3;
        let mean = a.step(1.0, w, h);
        // exact: 1 - (1 - e^{-wh}) / (wh)
        let x: f64 = w * h;
        assert!((mean - (1.0 - (1.0 - (-x).exp()) / x)).abs() < 1e-12);
        assert!((a.current() - (1.0 - (-x).exp())).abs() < 1e-12);
        for _ in 0..200 {
            a.step(1.0, w, h);
        }
        assert!((a.current() - 1.0).abs() < 1e-9);
        // tiny bandwidth: no 0/0
        let mut a = Amplifier::default();
        assert!(a.step(1.0, 1e-300, 1e-3).abs() < 1e-6);
    }

    #[test]
    fn validate_rejects_nonsense() {
        assert!(cfg().validate().is_ok());
        let mut c = cfg();
        c.pwm_bits = 17;
        assert!(c.validate().unwrap_err().contains("pwm_bits"));
        let mut c = cfg();
        c.encoder_lines = 0;
        assert!(c.validate().is_err());
        let mut c = cfg();
        c.gear[2] = 0.0;
        assert!(c.validate().unwrap_err().contains("gear_1"));
        let mut c = cfg();
        c.amp_bandwidth = -1.0;
        assert!(c.validate().is_err());
        // finite parameters whose products overflow
        let mut c = cfg();
        c.k_t = 1e300;
        c.gear[2] = 1e10;
        assert!(c.validate().unwrap_err().contains("k_t G i_max"));
        let mut c = cfg();
        c.k_t = f64::MAX;
        assert!(c.validate().unwrap_err().contains("k_t G i_max"));
    }
}
