//! The in-process backend: an `fmi_layer` [`Model`] run as a [`Slave`] without
//! packaging or `dlopen`. Every call goes through the layer's safe
//! [`fmi_layer::Instance`], the very code the exported C ABI calls after turning
//! pointers into slices: the same state machine, the same checks of value
//! references, types, bounds and phases, the same FMU state. What it skips is the
//! C boundary itself (`fmi2Instantiate`'s GUID and resource checks, pointer checks).
//!
//! The model's log lines go to the `log` crate (target = the instance name); a
//! refused call's error carries the layer's message.
//!
//! ```
//! # use nhwmm_cosim::{local::LocalSlave, Slave};
//! # fn run<M: fmi_layer::Model>() -> Result<(), nhwmm_cosim::Error> {
//! let mut plant = LocalSlave::<M>::new("plant")?;
//! plant.setup(0.0, None)?;
//! plant.exit_init()?;
//! plant.do_step(0.0, 1e-3)?;
//! # Ok(()) }
//! ```

use crate::slave::{from_fmi2_booleans, to_fmi2_booleans, Causality, Kind, Slave, Variable};
use crate::{Error, Result};
use fmi_layer::instance::CallResult;
use fmi_layer::{Instance, Model, Status};
use std::sync::Arc;

/// The `log` level of an FMI status.
fn level(status: Status) -> log::Level {
    match status {
        Status::Ok | Status::Pending => log::Level::Info,
        Status::Warning | Status::Discard => log::Level::Warn,
        Status::Error | Status::Fatal => log::Level::Error,
    }
}

fn causality(c: model_description::Causality) -> Causality {
    use model_description::Causality as C;
    match c {
        C::Parameter => Causality::Parameter,
        C::CalculatedParameter => Causality::CalculatedParameter,
        C::Input => Causality::Input,
        C::Output => Causality::Output,
        C::Local => Causality::Local,
        C::Independent => Causality::Independent,
    }
}

fn kind(t: model_description::VarType) -> Kind {
    use model_description::VarType as T;
    match t {
        T::Real => Kind::Real,
        T::Integer => Kind::Integer,
        T::Boolean => Kind::Boolean,
        T::String => Kind::String,
    }
}

/// One in-process instance of `M`.
pub struct LocalSlave<M: Model> {
    instance: Instance<M>,
    name: String,
    identifier: &'static str,
    guid: &'static str,
    variables: Vec<Variable>,
    time: f64,
    /// `fmi2Boolean` buffer, grown once to the largest call
    booleans: Vec<i32>,
    /// [`Slave::keep_state`]'s state (serialized: the layer's own format)
    kept: Vec<u8>,
    capabilities: model_description::Capabilities,
}

impl<M: Model> LocalSlave<M> {
    /// A new instance called `name`, logging warnings and errors.
    pub fn new(name: &str) -> Result<Self> {
        Self::with_logging(name, false)
    }

    /// A new instance called `name`; `debug` enables every log category.
    pub fn with_logging(name: &str, debug: bool) -> Result<Self> {
        let target = name.to_owned();
        let sink: fmi_layer::logger::Sink = Arc::new(move |status, category, message| {
            log::log!(target: &target, level(status), "[{category}] {message}");
        });
        let instance = fmi_layer::local::instantiate::<M>(name, sink, debug)
            .map_err(|e| Error::Load(format!("instantiating {name} in process: {e}")))?;
        let described = fmi_layer::local::described::<M>().map_err(Error::Load)?;
        let variables = described
            .info
            .variables
            .iter()
            .map(|d| Variable {
                name: d.name.to_owned(),
                vr: d.vr,
                kind: kind(d.ty),
                causality: causality(d.causality),
                unit: d.unit.map(str::to_owned),
                description: d.description.to_owned(),
            })
            .collect();
        Ok(Self {
            instance,
            name: name.to_owned(),
            identifier: described.info.model_identifier,
            guid: &described.guid,
            variables,
            time: 0.0,
            booleans: Vec::new(),
            kept: Vec::new(),
            capabilities: described.info.capabilities,
        })
    }

    /// The layer's instance, for what this wrapper does not cover.
    pub fn instance(&mut self) -> &mut Instance<M> {
        &mut self.instance
    }

    /// Maps a refusal to an [`Error::Call`], or a discarded step (the model's
    /// [`fmi_layer::ModelError::Discard`], status fmi2Discard) to
    /// [`Error::Discarded`], logged as the ABI would log it.
    fn check<T>(&self, call: impl FnOnce() -> String, r: CallResult<T>) -> Result<T> {
        r.map_err(|e| {
            let call = call();
            let status = e.status();
            self.instance
                .logger()
                .status(status, &format!("{call}: {e}"));
            let why = Some(e.message().to_owned());
            match e {
                fmi_layer::ModelError::Discard(_) => Error::Discarded {
                    instance: self.name.clone(),
                    call,
                    why,
                },
                _ => Error::Call {
                    instance: self.name.clone(),
                    call,
                    status: status.name().to_owned(),
                    why,
                },
            }
        })
    }
}

impl<M: Model> Slave for LocalSlave<M> {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn model_identifier(&self) -> &str {
        self.identifier
    }
    fn guid(&self) -> &str {
        self.guid
    }
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn variable(&self, name: &str) -> Result<&Variable> {
        // the declaration's vr is the position in the table
        match fmi_layer::local::described::<M>().map(|d| d.info.find(name)) {
            Ok(Some(d)) => Ok(&self.variables[d.vr as usize]),
            _ => crate::slave::find(&[], self.identifier, name),
        }
    }
    fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<()> {
        let r = self.instance.setup_experiment(None, start, stop);
        self.check(|| "fmi2SetupExperiment".into(), r)?;
        let r = self.instance.enter_initialization_mode();
        self.check(|| "fmi2EnterInitializationMode".into(), r)?;
        self.time = start;
        Ok(())
    }
    fn exit_init(&mut self) -> Result<()> {
        let r = self.instance.exit_initialization_mode();
        self.check(|| "fmi2ExitInitializationMode".into(), r)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        let r = self.instance.do_step(t, h);
        self.check(|| format!("fmi2DoStep({t}, {h})"), r)?;
        self.time = t + h;
        Ok(())
    }
    fn terminate(&mut self) -> Result<()> {
        let r = self.instance.terminate();
        self.check(|| "fmi2Terminate".into(), r)
    }
    fn reset(&mut self) -> Result<()> {
        let r = self.instance.reset();
        self.check(|| "fmi2Reset".into(), r)?;
        self.time = 0.0;
        Ok(())
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn set_reals(&mut self, vrs: &[u32], xs: &[f64]) -> Result<()> {
        let r = self.instance.set_real(vrs, xs);
        self.check(|| format!("fmi2SetReal({vrs:?})"), r)
    }
    fn get_reals_into(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        let r = self.instance.get_real(vrs, out);
        self.check(|| format!("fmi2GetReal({vrs:?})"), r)
    }
    fn set_integers(&mut self, vrs: &[u32], xs: &[i32]) -> Result<()> {
        let r = self.instance.set_integer(vrs, xs);
        self.check(|| format!("fmi2SetInteger({vrs:?})"), r)
    }
    fn get_integers_into(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        let r = self.instance.get_integer(vrs, out);
        self.check(|| format!("fmi2GetInteger({vrs:?})"), r)
    }
    fn set_booleans(&mut self, vrs: &[u32], xs: &[bool]) -> Result<()> {
        let r = self
            .instance
            .set_boolean(vrs, to_fmi2_booleans(&mut self.booleans, xs));
        self.check(|| format!("fmi2SetBoolean({vrs:?})"), r)
    }
    fn get_booleans_into(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<()> {
        self.booleans.resize(vrs.len(), 0);
        let r = self.instance.get_boolean(vrs, &mut self.booleans);
        self.check(|| format!("fmi2GetBoolean({vrs:?})"), r)?;
        from_fmi2_booleans(&self.booleans, out);
        Ok(())
    }
    fn set_strings(&mut self, vrs: &[u32], xs: &[&str]) -> Result<()> {
        let r = self.instance.set_string(vrs, xs);
        self.check(|| format!("fmi2SetString({vrs:?})"), r)
    }
    fn get_strings_into(&mut self, vrs: &[u32], out: &mut [String]) -> Result<()> {
        let r = self.instance.get_string(vrs, out);
        self.check(|| format!("fmi2GetString({vrs:?})"), r)
    }
    fn save_state(&mut self) -> Result<Vec<u8>> {
        let r = self.instance.serialize_state();
        self.check(|| "fmi2SerializeFMUstate".into(), r)
    }
    fn restore_state(&mut self, bytes: &[u8], time: f64) -> Result<()> {
        let r = self.instance.restore_state(bytes);
        self.check(|| "fmi2DeSerializeFMUstate".into(), r)?;
        self.time = time;
        Ok(())
    }
    fn can_keep_state(&self) -> bool {
        self.capabilities.can_get_and_set_fmu_state
    }
    fn can_vary_step(&self) -> bool {
        self.capabilities
            .can_handle_variable_communication_step_size
    }
    fn keep_state(&mut self) -> Result<()> {
        let r = self.instance.serialize_state();
        self.kept = self.check(|| "fmi2GetFMUstate".into(), r)?;
        Ok(())
    }
    fn restore_kept(&mut self, time: f64) -> Result<()> {
        if self.kept.is_empty() {
            return Err(Error::Experiment(format!(
                "{}: no FMU state kept to restore",
                self.name
            )));
        }
        let r = self.instance.restore_state(&self.kept);
        self.check(|| "fmi2SetFMUstate".into(), r)?;
        self.time = time;
        Ok(())
    }
}

impl<M: Model> std::fmt::Debug for LocalSlave<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LocalSlave({} of {})", self.name, self.identifier)
    }
}
