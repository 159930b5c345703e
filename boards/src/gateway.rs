//! NhwmmGateway as a co-simulation model.
//!
//! Timing (both modes): `fmi2DoStep(t_k, h)` samples the inputs set before the call
//! (the controller's torque commands at `t_k`, and in emulated mode the plant's
//! joint angles, which are the plant's state at `t_k`), and the outputs read after
//! the call are what holds over `[t_k, t_k + h)`:
//! - `duty_*` are the codes of the commands sampled at `t_k`, and `tau_*` the
//!   torques the amplifiers deliver for them over the step (ideal amplifiers: at
//!   once; with `amp_bandwidth > 0`: the first-order lag's exact mean over the step);
//! - emulated: the encoder board samples the angles at `t_k` (sample `s_k`); the
//!   `count_*` / `*_enc` outputs after `doStep(t_k)` are `s_{k-d}`, `d = encoder_delay`,
//!   or the first sample `s_0` while `k < d`. Before the first step (initialization)
//!   they are the counts of the angle inputs at initialization.
//! - link: the PWM command goes out at `T(t_k)` (with `real_time`); the outputs are the
//!   counts of the report answering it, sampled by the boards when they applied it
//!   (so `encoder_delay` is not used: the link's own latency is real).
//!
//! FMU state: in emulated mode everything is saved and restored. In link mode
//! `fmi2GetFMUstate` and `fmi2SetFMUstate` are refused (fmi2Error, logged): the
//! boards and the robot behind them cannot be rewound, and the link (a socket or a
//! device) cannot be serialized ([`Gateway::check_fmu_state`]). A state saved
//! before `fmi2ExitInitializationMode` holds no link and restores in either mode.

use crate::boards::{Amplifier, BoardConfig, SampleDelay, Unwrapper, JOINTS};
use crate::link::{BoardSample, Link, LinkConfig};
use crate::realtime::{make_current_thread_realtime, Pacer, RtRequest};
use crate::transport::Endpoint;
use crate::variables::{GatewayInputs, GatewayLog, GatewayOutputs, GatewayParameters, VAR};
use fmi_layer::{Logger, Model, ModelError, Status, Values};
use model_description::ModelInfo;
use serde::{Deserialize, Serialize};
use std::time::Duration;

impl GatewayInputs {
    /// The torque commands, per joint.
    fn commands(&self) -> [f64; JOINTS] {
        [
            self.tau_R_cmd,
            self.tau_L_cmd,
            self.tau_1_cmd,
            self.tau_2_cmd,
        ]
    }

    /// The true joint angles (emulated mode), per joint.
    fn angles(&self) -> [f64; JOINTS] {
        [self.theta_R, self.theta_L, self.q_1, self.q_2]
    }
}

/// The longest step `real_time` paces (one call waits up to this long).
pub const MAX_PACED_STEP: f64 = 1.0;

/// Why FMU states are refused in link mode.
pub const LINK_MODE_STATE: &str = "FMU states are not supported in link mode (mode = 1): the boards and the robot behind them cannot be rewound, and the byte link cannot be saved. Use fmi2Reset and initialize again, or mode = 0 (emulated boards) for runs that need FMU states";

/// The default `rt_priority`: above the kernel's threaded interrupt handlers (50),
/// below its own real-time threads (99).
pub const DEFAULT_RT_PRIORITY: i32 = 80;

/// Overruns logged one by one before the log thins out to every 1000th.
const OVERRUNS_LOGGED: u64 = 10;

fmi_layer::enumerated! {
    /// Where the boards are (`mode`).
    pub enum Mode for "mode" {
        /// emulated here, on the plant's angles
        Emulated = 0 => "emulated boards",
        /// over the byte link
        Link = 1 => "boards over the byte link",
    }
}

/// The link handle: not cloned (a copy of the model does not own the link) and
/// not serialized (a socket cannot be).
#[derive(Default)]
pub struct LinkSlot(pub Option<Box<Link>>);

impl Clone for LinkSlot {
    fn clone(&self) -> Self {
        Self(None)
    }

    /// Keeps this slot's own link: the layer puts a model back from its pre-step
    /// copy (which holds no link) after a failed step, and the link stays open.
    fn clone_from(&mut self, _source: &Self) {}
}

impl std::fmt::Debug for LinkSlot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "LinkSlot(open)"
        } else {
            "LinkSlot(none)"
        })
    }
}

/// Everything one step commits, computed before anything is committed.
struct StepOutputs {
    duties: [i32; JOINTS],
    torques: [f64; JOINTS],
    counts: [i32; JOINTS],
    angles: [f64; JOINTS],
}

#[derive(Debug, Serialize, Deserialize)]
/// The NhwmmGateway model: boards, counters, amplifiers and, in link mode, the link.
pub struct Gateway {
    boards: BoardConfig,
    mode: Mode,
    real_time: bool,
    timeout: f64,
    endpoint: Option<String>,
    delay: SampleDelay,
    unwrap: [Unwrapper; JOINTS],
    amps: [Amplifier; JOINTS],
    pacer: Pacer,
    frame_errors: u64,
    /// link mode with real_time: what the stepping thread asks for
    rt: RtRequest,
    /// whether [`Self::rt`] was applied (at the first paced link step); a restored
    /// instance applies it again
    #[serde(skip)]
    rt_applied: bool,
    #[serde(skip)]
    link: LinkSlot,
}

impl Clone for Gateway {
    fn clone(&self) -> Self {
        let mut g = Self {
            boards: self.boards,
            mode: self.mode,
            real_time: self.real_time,
            timeout: self.timeout,
            endpoint: None,
            delay: SampleDelay::new(0),
            unwrap: self.unwrap,
            amps: self.amps,
            pacer: self.pacer.clone(),
            frame_errors: self.frame_errors,
            rt: self.rt,
            rt_applied: self.rt_applied,
            link: LinkSlot(None),
        };
        g.clone_from(self);
        g
    }

    /// Field by field, reusing the delay line's and the endpoint's buffers: the
    /// layer copies the model before every step.
    fn clone_from(&mut self, s: &Self) {
        self.boards = s.boards;
        self.mode = s.mode;
        self.real_time = s.real_time;
        self.timeout = s.timeout;
        self.endpoint.clone_from(&s.endpoint);
        self.delay.clone_from(&s.delay);
        self.unwrap = s.unwrap;
        self.amps = s.amps;
        self.pacer.clone_from(&s.pacer);
        self.frame_errors = s.frame_errors;
        self.rt = s.rt;
        self.rt_applied = s.rt_applied;
        self.link.clone_from(&s.link);
    }
}

pub(crate) fn boards_of(p: &GatewayParameters) -> BoardConfig {
    BoardConfig {
        k_t: p.k_t,
        gear: [p.gear_w, p.gear_w, p.gear_1, p.gear_2],
        encoder_lines: p.encoder_lines,
        pwm_bits: p.pwm_bits,
        i_max: p.i_max,
        amp_bandwidth: p.amp_bandwidth,
    }
}

fn saturate_i64(x: u64) -> i32 {
    i32::try_from(x).unwrap_or(i32::MAX)
}

impl Gateway {
    /// Overruns counted so far (real-time pacing).
    pub fn overruns(&self) -> u64 {
        self.pacer.overruns()
    }

    /// How late the last paced step started (wake-up jitter), for benchmarks.
    pub fn last_start_lateness(&self) -> Duration {
        self.pacer.last_start_lateness()
    }

    /// The open link, if any (for tools and tests).
    pub fn link(&self) -> Option<&Link> {
        self.link.0.as_deref()
    }

    /// How this instance reaches its boards.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    fn duties(&self, u: &GatewayInputs) -> [i32; JOINTS] {
        let cmd = u.commands();
        std::array::from_fn(|j| self.boards.duty(j, cmd[j]))
    }

    fn angles_of(&self, unwrap: &mut [Unwrapper; JOINTS], counts: [i32; JOINTS]) -> [f64; JOINTS] {
        std::array::from_fn(|j| {
            let n = unwrap[j].update(counts[j]);
            self.boards.angle_of_count(j, n)
        })
    }

    fn write(&self, v: &mut Values, o: &StepOutputs, rtt: f64) {
        let (tau, enc, count, duty) = (o.torques, o.angles, o.counts, o.duties);
        VAR.outputs.write(
            v,
            &GatewayOutputs {
                tau_R: tau[0],
                tau_L: tau[1],
                tau_1: tau[2],
                tau_2: tau[3],
                theta_R_enc: enc[0],
                theta_L_enc: enc[1],
                q_1_enc: enc[2],
                q_2_enc: enc[3],
                count_R: count[0],
                count_L: count[1],
                count_1: count[2],
                count_2: count[3],
                duty_R: duty[0],
                duty_L: duty[1],
                duty_1: duty[2],
                duty_2: duty[3],
                overruns: saturate_i64(self.pacer.overruns()),
                frame_errors: saturate_i64(self.frame_errors),
                link_rtt: rtt,
            },
        );
    }

    /// One step of the emulated boards; it cannot fail, so it updates the delay
    /// line, the unwrappers and the amplifiers in place (no copy per step).
    fn emulated_step(&mut self, u: &GatewayInputs, h: f64) -> StepOutputs {
        let duties = self.duties(u);
        let torques = std::array::from_fn(|j| {
            let i_ref = self.boards.current_of_duty(duties[j]);
            let i = self.amps[j].step(i_ref, self.boards.amp_bandwidth, h);
            self.boards.torque_per_amp(j) * i
        });
        let angle = u.angles();
        let sample = std::array::from_fn(|j| self.boards.count(j, angle[j]));
        let counts = self.delay.push(sample);
        let mut unwrap = self.unwrap;
        let angles = self.angles_of(&mut unwrap, counts);
        self.unwrap = unwrap;
        StepOutputs {
            duties,
            torques,
            counts,
            angles,
        }
    }

    /// The outputs before the first step, from the initial counts.
    fn write_initial(
        &mut self,
        values: &mut Values,
        duties: [i32; JOINTS],
        torques: [f64; JOINTS],
        counts: [i32; JOINTS],
    ) {
        let mut unwrap = self.unwrap;
        let angles = self.angles_of(&mut unwrap, counts);
        self.unwrap = unwrap;
        let out = StepOutputs {
            duties,
            torques,
            counts,
            angles,
        };
        self.write(values, &out, 0.0);
    }

    fn link_error(&self, e: impl std::fmt::Display) -> String {
        match &self.endpoint {
            Some(ep) => format!("{e} [link {ep}]"),
            None => e.to_string(),
        }
    }
}

fn rt_request(v: &GatewayParameters) -> Result<RtRequest, String> {
    let p = v.rt_priority;
    let priority = u8::try_from(p)
        .ok()
        .filter(|p| *p <= 99)
        .ok_or_else(|| format!("rt_priority = {p} must lie in 0..=99"))?;
    let c = v.rt_cpu;
    let cpu = match c {
        -1 => None,
        c => Some(
            usize::try_from(c).map_err(|_| format!("rt_cpu = {c} must be -1 or a CPU number"))?,
        ),
    };
    let spin = v.rt_spin;
    if !(spin.is_finite() && (0.0..=MAX_PACED_STEP).contains(&spin)) {
        return Err(format!(
            "rt_spin = {spin} s must lie in [0, {MAX_PACED_STEP}]"
        ));
    }
    Ok(RtRequest {
        priority,
        cpu,
        spin: Duration::from_secs_f64(spin),
    })
}

/// How long the stepping thread spins before a slot and for a report: `rt_spin`
/// with `real_time`, never without it.
fn spin_of(real_time: bool, rt: &RtRequest) -> Duration {
    if real_time {
        rt.spin
    } else {
        Duration::ZERO
    }
}

/// `spin`: how long an exchange waits for the report spinning ([`spin_of`]).
fn link_config(
    v: &GatewayParameters,
    boards: &BoardConfig,
    timeout: f64,
    spin: Duration,
) -> Result<LinkConfig, String> {
    let endpoint = Endpoint::parse(&v.link)?;
    let frame_log = match v.frame_log.trim() {
        "" => None,
        p => Some(p.into()),
    };
    Ok(LinkConfig {
        endpoint,
        timeout: Duration::from_secs_f64(timeout),
        pwm_bits: u8::try_from(boards.pwm_bits).unwrap_or(0),
        frame_log,
        spin,
    })
}

impl Model for Gateway {
    fn model_info() -> ModelInfo {
        crate::variables::model_info()
    }

    /// Pure: validates and builds the boards. In link mode nothing is opened; the
    /// encoder outputs previewed in initialization mode are zero counts until
    /// [`Self::start`] has the boards' first report.
    fn configure(values: &mut Values, _start_time: f64, _log: &Logger) -> Result<Self, ModelError> {
        let p = VAR.parameters.read(values)?;
        let u = VAR.inputs.read(values)?;
        let boards = boards_of(&p);
        boards.validate()?;
        let mode = p.mode;
        let timeout = p.timeout;
        if !(timeout.is_finite() && timeout > 0.0 && timeout <= 3600.0) {
            return Err(format!("timeout = {timeout} s must lie in (0, 3600]").into());
        }
        let delay = p.encoder_delay;
        let delay =
            usize::try_from(delay).map_err(|_| format!("encoder_delay = {delay} must be >= 0"))?;
        let real_time = p.real_time;
        let rt = rt_request(&p)?;
        let mut gw = Self {
            boards,
            mode,
            real_time,
            timeout,
            endpoint: None,
            delay: SampleDelay::new(delay),
            unwrap: [Unwrapper::default(); JOINTS],
            amps: [Amplifier::default(); JOINTS],
            pacer: Pacer::new(spin_of(real_time, &rt)),
            frame_errors: 0,
            rt,
            rt_applied: false,
            link: LinkSlot(None),
        };
        let duties = gw.duties(&u);
        let ideal: [f64; JOINTS] = std::array::from_fn(|j| boards.torque_of_duty(j, duties[j]));
        let (counts, torques) = match mode {
            Mode::Emulated => {
                let angle = u.angles();
                let counts = std::array::from_fn(|j| boards.count(j, angle[j]));
                // a lagging amplifier starts at rest
                let torques = if boards.amp_bandwidth > 0.0 {
                    [0.0; JOINTS]
                } else {
                    ideal
                };
                (counts, torques)
            }
            Mode::Link => {
                // checked now, so a bad address is refused before anything opens
                let cfg = link_config(&p, &boards, timeout, Duration::ZERO)?;
                gw.endpoint = Some(cfg.endpoint.to_string());
                ([0; JOINTS], [0.0; JOINTS])
            }
        };
        gw.write_initial(values, duties, torques, counts);
        Ok(gw)
    }

    /// Link mode: opens the link (handshake, frame log) and writes the counts of
    /// the boards' first report.
    fn start(&mut self, values: &mut Values, log: &Logger) -> Result<(), ModelError> {
        if self.mode != Mode::Link {
            return Ok(());
        }
        let spin = spin_of(self.real_time, &self.rt);
        let cfg = link_config(
            &VAR.parameters.read(values)?,
            &self.boards,
            self.timeout,
            spin,
        )?;
        if !self.real_time {
            log.warning(
                "link mode without real_time: the steps go out as fast as the master makes them; boards triggered by the commands (the board emulator's default) follow them, boards on their own clock drift from simulated time",
            );
        }
        let (link, sample) = Link::open(cfg)?;
        log.log(
            Status::Ok,
            GatewayLog::Link,
            &format!(
                "handshake with the boards at {}: {}-bit PWM, counts {:?}, board tick {}",
                link.endpoint(),
                link.board_pwm_bits,
                sample.counts,
                sample.tick
            ),
        );
        self.frame_errors = link.stats.frame_errors;
        self.link = LinkSlot(Some(Box::new(link)));
        self.unwrap = [Unwrapper::default(); JOINTS];
        let duties = self.duties(&VAR.inputs.read(values)?);
        // nothing is commanded before the first step: the amplifiers are at zero
        self.write_initial(values, duties, [0.0; JOINTS], sample.counts);
        Ok(())
    }

    /// A paced step waits for the wall clock: bounded at [`MAX_PACED_STEP`].
    fn check_step(&self, h: f64) -> Result<(), ModelError> {
        if self.real_time && h > MAX_PACED_STEP {
            return Err(format!(
                "a step of h = {h} s with real_time would hold this call on the wall clock for that long; paced steps are at most {MAX_PACED_STEP} s"
            ).into());
        }
        Ok(())
    }

    fn check_restored(&self, _values: &Values) -> Result<(), ModelError> {
        if self.mode == Mode::Link {
            return Err(LINK_MODE_STATE.into());
        }
        self.boards.validate()?;
        if !(self.timeout.is_finite() && self.timeout > 0.0 && self.timeout <= 3600.0) {
            return Err(format!("timeout = {} s must lie in (0, 3600]", self.timeout).into());
        }
        Ok(())
    }

    /// Link mode: refused, see [`LINK_MODE_STATE`].
    fn check_fmu_state(&self) -> Result<(), ModelError> {
        match self.mode {
            Mode::Emulated => Ok(()),
            Mode::Link => Err(self.link_error(LINK_MODE_STATE).into()),
        }
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        log: &Logger,
    ) -> Result<(), ModelError> {
        let u = VAR.inputs.read(values)?;
        if self.real_time && self.mode == Mode::Link && !self.rt_applied {
            self.rt_applied = true;
            self.apply_rt(log);
        }
        let slot = self.real_time.then(|| self.pacer.start(t, h));
        let mut rtt = 0.0;
        match self.mode {
            Mode::Emulated => {
                let out = self.emulated_step(&u, h);
                self.finish_step(slot, t, h, log);
                self.write(values, &out, rtt);
            }
            Mode::Link => {
                let duties = self.duties(&u);
                let codes: [i16; JOINTS] =
                    std::array::from_fn(|j| i16::try_from(duties[j]).unwrap_or(0));
                let Some(link) = self.link.0.as_mut() else {
                    return Err(self.link_error("the link to the boards is not open").into());
                };
                let before = link.stats;
                let result = link.exchange(codes);
                let after = link.stats;
                self.frame_errors = after.frame_errors;
                rtt = link.last_rtt.as_secs_f64();
                if after.frame_errors > before.frame_errors || after.resends > before.resends {
                    log.log(
                        Status::Ok,
                        GatewayLog::Link,
                        &format!(
                            "t = {} s: {} frame(s) rejected, {} command(s) sent again ({} rejected in all)",
                            fmi_layer::logger::seconds(t),
                            after.frame_errors - before.frame_errors,
                            after.resends - before.resends,
                            after.frame_errors
                        ),
                    );
                }
                let sample: BoardSample = result.map_err(|e| self.link_error(e))?;
                let mut unwrap = self.unwrap;
                let angles = self.angles_of(&mut unwrap, sample.counts);
                self.unwrap = unwrap;
                let out = StepOutputs {
                    duties,
                    torques: std::array::from_fn(|j| self.boards.torque_of_duty(j, duties[j])),
                    counts: sample.counts,
                    angles,
                };
                self.finish_step(slot, t, h, log);
                self.write(values, &out, rtt);
            }
        }
        Ok(())
    }
}

impl Gateway {
    /// Gives the stepping thread its real-time treatment (once, before the first
    /// paced link step: not on the periodic path) and says what it got.
    fn apply_rt(&self, log: &Logger) {
        let outcome = make_current_thread_realtime(&self.rt);
        let msg = format!(
            "real-time treatment of the stepping thread: {}",
            outcome.describe()
        );
        if outcome.is_degraded() {
            log.warning(&format!("{msg}; carrying on without it"));
        } else {
            log.log(Status::Ok, GatewayLog::RealTime, &msg);
        }
    }

    fn finish_step(&mut self, slot: Option<crate::realtime::Slot>, t: f64, h: f64, log: &Logger) {
        let Some(slot) = slot else { return };
        if let Some(late) = self.pacer.finish(slot, t + h) {
            let n = self.pacer.overruns();
            let msg = format!(
                "real-time overrun #{n}: the step [{}, {}] s ended {:.3} ms after its wall-clock slot; the schedule slips by that much",
                fmi_layer::logger::seconds(t),
                fmi_layer::logger::seconds(t + h),
                late.as_secs_f64() * 1e3
            );
            log.log(Status::Ok, GatewayLog::RealTime, &msg);
            if n <= OVERRUNS_LOGGED || n.checked_rem(1000) == Some(0) {
                log.warning(&msg);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_layer::Values;

    fn values() -> Values {
        Values::from_starts(&crate::variables::model_info())
    }

    fn init(v: &mut Values) -> Gateway {
        Gateway::configure(v, 0.0, &Logger::silent()).unwrap()
    }

    fn configure_and_start(v: &mut Values) -> Result<Gateway, String> {
        let mut g = Gateway::configure(v, 0.0, &Logger::silent())?;
        g.start(v, &Logger::silent())?;
        Ok(g)
    }

    #[test]
    fn emulated_defaults_follow_the_spec_formulas() {
        let mut v = values();
        let c = BoardConfig::default();
        v.set_real(VAR.inputs.tau_1_cmd, 3.0);
        v.set_real(VAR.inputs.q_1, 1.0);
        let mut g = init(&mut v);
        assert_eq!(v.integer(VAR.outputs.duty_1), c.duty(2, 3.0));
        assert_eq!(v.integer(VAR.outputs.count_1), c.count(2, 1.0));
        g.do_step(&mut v, 0.0, 1e-3, &Logger::silent()).unwrap();
        let d = (1023.0f64 * 3.0 / (0.0302 * 66.0) / 5.0).round() as i32;
        assert_eq!(v.integer(VAR.outputs.duty_1), d);
        assert!(
            (v.real(VAR.outputs.tau_1) - 0.0302 * 66.0 * 5.0 * f64::from(d) / 1023.0).abs() < 1e-12
        );
        let n = (1.0f64 * 66.0 * 2000.0 / std::f64::consts::TAU).floor();
        assert_eq!(v.integer(VAR.outputs.count_1), n as i32);
        assert!(
            (v.real(VAR.outputs.q_1_enc) - n * std::f64::consts::TAU / (2000.0 * 66.0)).abs()
                < 1e-12
        );
        assert_eq!(v.integer(VAR.outputs.frame_errors), 0);
    }

    /// Before any input is set, the encoder outputs are the counts of case 1's
    /// initial pose (the angle inputs' starts), within one count of the angles: what
    /// an importer reading outputs in initialization mode passes on to the controller.
    #[test]
    fn the_initial_encoder_outputs_are_those_of_case_1s_pose() {
        let mut v = values();
        init(&mut v);
        let pose = nhwmm_robot::cases::CASES[0].pose;
        let (q1, q2) = nhwmm_robot::kinematics::relative_joint_angles(&pose.state().q);
        assert!(q2.abs() > 0.1, "case 1's arm is not folded: q_2 = {q2}");
        let c = BoardConfig::default();
        for (j, (enc, q)) in [(VAR.outputs.q_1_enc, q1), (VAR.outputs.q_2_enc, q2)]
            .into_iter()
            .enumerate()
        {
            let j = j + 2;
            assert_eq!(
                v.integer(
                    [
                        VAR.outputs.count_R,
                        VAR.outputs.count_L,
                        VAR.outputs.count_1,
                        VAR.outputs.count_2
                    ][j]
                ),
                c.count(j, q)
            );
            let e = v.real(enc);
            assert!(e <= q && q - e < 1.0 / c.counts_per_rad(j), "{e} vs {q}");
        }
        assert_eq!(v.real(VAR.outputs.theta_R_enc), 0.0);
    }

    #[test]
    fn encoder_delay_shifts_the_samples() {
        for delay in 0..=2 {
            let mut v = values();
            v.set_integer(VAR.parameters.encoder_delay, delay);
            let mut g = init(&mut v);
            let c = BoardConfig::default();
            let mut seen = vec![];
            for k in 0..6 {
                v.set_real(VAR.inputs.theta_R, 0.01 * f64::from(k));
                g.do_step(&mut v, f64::from(k) * 1e-3, 1e-3, &Logger::silent())
                    .unwrap();
                seen.push(v.integer(VAR.outputs.count_R));
            }
            let want: Vec<i32> = (0..6)
                .map(|k: i32| c.count(0, 0.01 * f64::from((k - delay).max(0))))
                .collect();
            assert_eq!(seen, want, "delay {delay}");
        }
    }

    #[test]
    fn rt_spin_outside_its_range_is_refused_and_zero_never_spins() {
        for bad in [-1e-4, f64::NAN, 2.0] {
            let mut v = values();
            v.set_real(VAR.parameters.rt_spin, bad);
            let e = Gateway::configure(&mut v, 0.0, &Logger::silent()).unwrap_err();
            assert!(e.contains("rt_spin"), "{e}");
        }
        let mut v = values();
        v.set_real(VAR.parameters.rt_spin, 0.0);
        v.set_boolean(VAR.parameters.real_time, true);
        let g = init(&mut v);
        assert_eq!(g.rt.spin, Duration::ZERO);
        assert_eq!(g.pacer.spin(), Duration::ZERO);
        // the declared default is the one the pacer uses
        let mut v = values();
        v.set_boolean(VAR.parameters.real_time, true);
        assert_eq!(init(&mut v).pacer.spin(), crate::realtime::DEFAULT_SPIN);
    }

    #[test]
    fn link_mode_needs_a_reachable_link_and_says_so() {
        let mut v = values();
        v.set_integer(VAR.parameters.mode.code(), 1);
        v.set_string(VAR.parameters.link, "nonsense");
        let e = Gateway::configure(&mut v, 0.0, &Logger::silent()).unwrap_err();
        assert!(e.contains("neither host:port"), "{e}");
        // a port nobody listens on: refused quickly
        let port = {
            let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
            l.local_addr().unwrap().port()
        };
        v.set_string(VAR.parameters.link, &format!("127.0.0.1:{port}"));
        // configuring opens nothing, so it succeeds; the start reaches out and fails
        assert!(Gateway::configure(&mut v, 0.0, &Logger::silent()).is_ok());
        let e = configure_and_start(&mut v).unwrap_err();
        assert!(e.contains("cannot reach the boards"), "{e}");
    }

    #[test]
    fn link_mode_refuses_fmu_states_and_emulated_mode_allows_them() {
        let mut v = values();
        let mut g = init(&mut v);
        assert_eq!(g.check_fmu_state(), Ok(()));
        assert_eq!(g.check_restored(&v), Ok(()));
        // a link-mode model (the link itself is not needed for the refusal)
        g.mode = Mode::Link;
        g.endpoint = Some("tcp 127.0.0.1:1".into());
        let e = g.check_fmu_state().unwrap_err();
        assert!(
            e.contains("not supported in link mode") && e.contains("tcp 127.0.0.1:1"),
            "{e}"
        );
        // a blob holding a link-mode model is refused as it is restored
        let e = g.check_restored(&v).unwrap_err();
        assert!(e.contains("not supported in link mode"), "{e}");
        // and a link-mode model without its link fails its step, saying so
        let e = g.do_step(&mut v, 0.0, 1e-3, &Logger::silent()).unwrap_err();
        assert!(e.contains("link to the boards is not open"), "{e}");
    }
}
