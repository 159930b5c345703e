//! One FMU instance and the FMI 2.0 semantics of every call, in safe Rust: the ABI
//! layer only turns pointers into slices and statuses.
//!
//! Refusals (a call in the wrong state, an unknown value reference, a non-finite or
//! out-of-range value, a fixed parameter after initialization, bad parameters at
//! `fmi2ExitInitializationMode`) return `fmi2Error`, log why, and change nothing:
//! the instance stays where it was, so a master can correct the input. A failed
//! `fmi2DoStep` moves to the error state, from which `fmi2Reset` or
//! `fmi2SetFMUstate` recover.

use crate::ffi::Status;
use crate::logger::Logger;
use crate::machine::{Call, Phase};
use crate::model::{Described, Model};
use crate::snapshot;
use crate::values::{check_bounds, check_set, lookup, Value, Values};
use model_description::{Causality, VarType};
use serde::{Deserialize, Serialize};

/// Everything an FMU state holds.
#[derive(Clone, Serialize, Deserialize)]
struct Saved<M> {
    phase: Phase,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    values: Values,
    model: Option<M>,
}

pub struct Instance<M: Model> {
    pub(crate) described: &'static Described,
    pub(crate) logger: Logger,
    phase: Phase,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    values: Values,
    model: Option<M>,
    /// outputs computed for reads in initialization mode are stale after a set
    init_outputs_stale: bool,
}

/// The result of a call: `Err` carries the message logged with `fmi2Error`.
pub type CallResult<T = ()> = Result<T, String>;

impl<M: Model> Instance<M> {
    pub fn new(described: &'static Described, logger: Logger) -> Self {
        Self {
            values: Values::from_starts(&described.info),
            described,
            logger,
            phase: Phase::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            model: None,
            init_outputs_stale: true,
        }
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// After a panic inside the model nothing about its state can be trusted.
    pub(crate) fn poison(&mut self) {
        self.phase = Phase::Error;
    }

    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    pub fn logger_mut(&mut self) -> &mut Logger {
        &mut self.logger
    }

    /// Refuses `call` unless the state machine allows it now.
    pub fn require(&self, call: Call) -> CallResult {
        if call.allowed_in(self.phase) {
            Ok(())
        } else {
            Err(format!(
                "{} is not allowed in state {}",
                call.name(),
                self.phase.name()
            ))
        }
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> CallResult {
        self.require(Call::SetupExperiment)?;
        if !start.is_finite() || stop.is_some_and(|s| !s.is_finite() || s < start) {
            return Err(format!(
                "invalid experiment: startTime {start}, stopTime {stop:?}"
            ));
        }
        if tolerance.is_some_and(|t| !t.is_finite() || t <= 0.0) {
            return Err(format!("invalid tolerance {tolerance:?}"));
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.require(Call::EnterInitializationMode)?;
        self.phase = Phase::InitializationMode;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.require(Call::ExitInitializationMode)?;
        let mut values = self.values.clone();
        let model = M::initialize(&mut values, self.start_time, &self.logger)
            .map_err(|e| format!("fmi2ExitInitializationMode: {e}"))?;
        self.values = values;
        self.model = Some(model);
        self.time = self.start_time;
        self.phase = Phase::StepComplete;
        Ok(())
    }

    pub fn terminate(&mut self) -> CallResult {
        self.require(Call::Terminate)?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    pub fn reset(&mut self) -> CallResult {
        self.require(Call::Reset)?;
        *self = Self::new(
            self.described,
            std::mem::replace(&mut self.logger, Logger::silent()),
        );
        Ok(())
    }

    /// In initialization mode, outputs read by the master are computed from the
    /// current parameters (on a scratch copy, so nothing is committed).
    fn refresh_initial_outputs(&mut self) {
        if self.phase != Phase::InitializationMode || !self.init_outputs_stale {
            return;
        }
        let mut scratch = self.values.clone();
        match M::initialize(&mut scratch, self.start_time, &self.logger) {
            Ok(_) => self.values = scratch,
            Err(e) => self.logger.warning(&format!(
                "initial outputs cannot be computed yet ({e}); returning the previous values"
            )),
        }
        self.init_outputs_stale = false;
    }

    /// Reads every `vr` into `out` with `pick`, refusing the whole call if one is bad.
    fn get<T>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        ty: VarType,
        pick: impl Fn(&Value) -> Option<T>,
    ) -> CallResult {
        self.require(Call::Get)?;
        self.refresh_initial_outputs();
        for vr in vrs {
            lookup(&self.described.info, *vr, ty)?;
        }
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            if let Some(x) = self.values.get(*vr).and_then(&pick) {
                *slot = x;
            }
        }
        Ok(())
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> CallResult {
        self.get(vrs, out, VarType::Real, |v| match v {
            Value::Real(x) => Some(*x),
            _ => None,
        })
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> CallResult {
        self.get(vrs, out, VarType::Integer, |v| match v {
            Value::Integer(x) => Some(*x),
            _ => None,
        })
    }

    /// Booleans in the C representation (`fmi2True`/`fmi2False`), so the ABI needs
    /// no conversion buffer on the per-step path.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> CallResult {
        self.get(vrs, out, VarType::Boolean, |v| match v {
            Value::Boolean(x) => Some(i32::from(*x)),
            _ => None,
        })
    }

    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> CallResult {
        self.get(vrs, out, VarType::String, |v| match v {
            Value::String(x) => Some(x.clone()),
            _ => None,
        })
    }

    /// Checks every pair first and writes only if all pass, so a refused call
    /// changes nothing.
    fn set<T: Copy>(
        &mut self,
        vrs: &[u32],
        xs: &[T],
        ty: VarType,
        check: impl Fn(&model_description::VarDecl, T) -> CallResult,
        write: impl Fn(&mut Values, u32, T),
    ) -> CallResult {
        self.require(Call::Set)?;
        let info = &self.described.info;
        for (vr, x) in vrs.iter().zip(xs) {
            let decl = check_set(info, *vr, ty, self.phase)?;
            check(decl, *x)?;
        }
        for (vr, x) in vrs.iter().zip(xs) {
            write(&mut self.values, *vr, *x);
        }
        self.init_outputs_stale = true;
        Ok(())
    }

    pub fn set_real(&mut self, vrs: &[u32], xs: &[f64]) -> CallResult {
        self.set(vrs, xs, VarType::Real, check_bounds, |v, vr, x| {
            v.set_real(vr, x)
        })
    }

    pub fn set_integer(&mut self, vrs: &[u32], xs: &[i32]) -> CallResult {
        self.set(
            vrs,
            xs,
            VarType::Integer,
            |d, x| check_bounds(d, f64::from(x)),
            |v, vr, x| v.set_integer(vr, x),
        )
    }

    /// Booleans in the C representation: any nonzero value is true.
    pub fn set_boolean(&mut self, vrs: &[u32], xs: &[i32]) -> CallResult {
        self.set(
            vrs,
            xs,
            VarType::Boolean,
            |_, _| Ok(()),
            |v, vr, x| v.set_boolean(vr, x != 0),
        )
    }

    pub fn set_string(&mut self, vrs: &[u32], xs: &[&str]) -> CallResult {
        self.set(
            vrs,
            xs,
            VarType::String,
            |_, _| Ok(()),
            |v, vr, x| v.set_string(vr, x),
        )
    }

    /// `fmi2DoStep`: `t` must continue from the last communication point.
    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        self.require(Call::DoStep)?;
        if !t.is_finite() || !h.is_finite() || h <= 0.0 {
            return Err(format!(
                "fmi2DoStep: currentCommunicationPoint {t} and communicationStepSize {h} must be finite, with a positive step"
            ));
        }
        // A master's k h and a sum of h differ by rounding only.
        let tolerance = 1e-9 * h.max(t.abs() * 1e-3) + 8.0 * f64::EPSILON * t.abs();
        if (t - self.time).abs() > tolerance {
            return Err(format!(
                "fmi2DoStep: currentCommunicationPoint {t} does not continue from the last communication point {}",
                self.time
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + 1e-9 * h.max(1e-9) + 8.0 * f64::EPSILON * stop.abs() {
                return Err(format!(
                    "fmi2DoStep: step to {} passes the stop time {stop} set in fmi2SetupExperiment",
                    t + h
                ));
            }
        }
        let Some(model) = self.model.as_mut() else {
            return Err("fmi2DoStep: the model was not initialized".into());
        };
        match model.do_step(&mut self.values, t, h, &self.logger) {
            Ok(()) => {
                self.time = t + h;
                Ok(())
            }
            Err(e) => {
                self.phase = Phase::Error;
                Err(format!("fmi2DoStep at t = {t}, h = {h}: {e}"))
            }
        }
    }

    pub fn last_successful_time(&self) -> CallResult<f64> {
        self.require(Call::GetStatus)?;
        Ok(self.time)
    }

    fn saved(&self) -> Saved<M> {
        Saved {
            phase: self.phase,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            values: self.values.clone(),
            model: self.model.clone(),
        }
    }

    /// The serialized FMU state (also what `fmi2GetFMUstate` keeps).
    pub fn serialize_state(&self) -> CallResult<Vec<u8>> {
        self.require(Call::GetFmuState)?;
        let info = &self.described.info;
        snapshot::encode(info.model_identifier, &self.described.guid, &self.saved())
    }

    /// Restores a state made by [`Self::serialize_state`] of the same model, in any
    /// instance of any process; refuses anything else and then changes nothing.
    pub fn restore_state(&mut self, bytes: &[u8]) -> CallResult {
        self.require(Call::SetFmuState)?;
        let info = &self.described.info;
        let saved: Saved<M> = snapshot::decode(info.model_identifier, &self.described.guid, bytes)?;
        if !saved.values.matches(info) {
            return Err("the FMU state does not fit this model's variables".into());
        }
        if saved.model.is_none()
            && matches!(
                saved.phase,
                Phase::StepComplete | Phase::StepFailed | Phase::Terminated
            )
        {
            return Err(
                "the FMU state is inconsistent: initialized but without model state".into(),
            );
        }
        self.phase = saved.phase;
        self.time = saved.time;
        self.start_time = saved.start_time;
        self.stop_time = saved.stop_time;
        self.values = saved.values;
        self.model = saved.model;
        self.init_outputs_stale = true;
        Ok(())
    }

    /// The causality of a value reference, for log lines.
    pub fn name_of(&self, vr: u32) -> &'static str {
        self.described
            .info
            .variables
            .get(vr as usize)
            .map_or("?", |d| d.name)
    }

    /// Whether `vr` is an input (used by tests).
    pub fn is_input(&self, vr: u32) -> bool {
        self.described
            .info
            .variables
            .get(vr as usize)
            .is_some_and(|d| d.causality == Causality::Input)
    }

    /// Logs a refusal and maps the result to a status.
    pub fn status_of(&self, call: &str, result: CallResult) -> Status {
        match result {
            Ok(()) => Status::Ok,
            Err(e) => {
                let msg = if e.starts_with("fmi2") {
                    e
                } else {
                    format!("{call}: {e}")
                };
                self.logger.error(&msg);
                Status::Error
            }
        }
    }
}
