//! The imported-FMU backend, on top of rust-fmi (`fmi` crate, FMI 2.0 CS): load an
//! `.fmu` as any outside tool does (unzip, read the modelDescription, load the
//! binary), instantiate Co-Simulation slaves ([`FmuSlave`], a [`Slave`]), and get/set
//! variables by name or value reference. The FMUs' log messages reach the `log`
//! crate; the application's logger hands them back ([`crate::log`]: install
//! [`crate::log::Logger`], or call [`crate::log::deliver`] from your own), so that a
//! refused call's error carries what the FMU logged during that call.
//!
//! ```no_run
//! # fn main() -> Result<(), nhwmm_cosim::Error> {
//! use nhwmm_cosim::{fmu::Fmu, Slave};
//! let plant = Fmu::load("dist/NhwmmPlant.fmu")?;
//! let mut s = plant.instantiate("plant", false)?;
//! s.setup(0.0, Some(1.0))?; // fmi2SetupExperiment + fmi2EnterInitializationMode
//! s.set_real("m_c", 18.0)?;
//! s.exit_init()?;
//! let (tau, x) = (plant.vr("tau_R")?, plant.vr("x_c")?);
//! for k in 0..1000 {
//!     s.set_reals(&[tau], &[0.3])?;
//!     s.do_step(k as f64 * 1e-3, 1e-3)?;
//! }
//! println!("x_c = {}", s.get_reals(&[x])?[0]);
//! # Ok(()) }
//! ```

use crate::slave::{
    find, from_fmi2_booleans, real_vr, to_fmi2_booleans, Causality, Kind, Slave, Value, Variable,
};
use crate::{log as fmu_log, Error, Result};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, FmuState, InstanceCS};
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::fmi2::Fmi2Error;
use fmi::traits::{FmiImport, FmiInstance, FmiStatus};
use std::collections::HashMap;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::Arc;

struct Inner {
    path: PathBuf,
    import: Fmi2Import,
    variables: Vec<Variable>,
    by_name: HashMap<String, usize>,
}

/// A loaded FMU (unzipped into a temporary directory that lives as long as it does).
#[derive(Clone)]
pub struct Fmu(Arc<Inner>);

/// The unit of every Real variable that has one (on the variable or on its declared
/// type), by name: rust-fmi's schema does not keep it; the workspace's serde model of
/// the modelDescription ([`model_description::schema`]) does.
fn real_units(xml: &str) -> Result<HashMap<String, String>> {
    let md = model_description::schema::Document::from_xml(xml)
        .map_err(|e| Error::Load(format!("modelDescription.xml: {e}")))?;
    let types: HashMap<String, String> = md
        .type_definitions
        .unwrap_or_default()
        .types
        .into_iter()
        .filter_map(|t| Some((t.name, t.real?.unit?)))
        .collect();
    Ok(md
        .model_variables
        .variables
        .into_iter()
        .filter_map(|v| {
            let r = v.real?;
            let unit = r.unit.or_else(|| types.get(&r.declared_type?).cloned())?;
            Some((v.name, unit))
        })
        .collect())
}

impl Fmu {
    /// Unzips and reads `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let import: Fmi2Import = fmi::import::from_path(path)
            .map_err(|e| Error::Load(format!("cannot import {}: {e}", path.display())))?;
        let md = import.model_description();
        if md.co_simulation.is_none() {
            return Err(Error::Load(format!(
                "{} has no Co-Simulation interface",
                path.display()
            )));
        }
        let xml_path = import.archive_path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&xml_path)
            .map_err(|e| Error::Load(format!("{}: {e}", xml_path.display())))?;
        let mut units = real_units(&xml)?;
        let variables: Vec<Variable> = md
            .model_variables
            .variables
            .iter()
            .map(|v| Variable {
                name: v.name.clone(),
                vr: v.value_reference,
                kind: match v.elem {
                    ScalarVariableElement::Real(_) => Kind::Real,
                    ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => {
                        Kind::Integer
                    }
                    ScalarVariableElement::Boolean(_) => Kind::Boolean,
                    ScalarVariableElement::String => Kind::String,
                },
                causality: v.causality.clone(),
                unit: units.remove(&v.name),
                description: v.description.clone().unwrap_or_default(),
            })
            .collect();
        let by_name = variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        Ok(Self(Arc::new(Inner {
            path: path.to_owned(),
            import,
            variables,
            by_name,
        })))
    }

    /// Where it was loaded from.
    pub fn path(&self) -> &Path {
        &self.0.path
    }

    /// The directory it was unzipped into (`modelDescription.xml`, `binaries/`, ...).
    pub fn archive_dir(&self) -> &Path {
        self.0.import.archive_path()
    }

    /// The Co-Simulation model identifier.
    pub fn model_identifier(&self) -> &str {
        self.0
            .import
            .model_description()
            .co_simulation
            .as_ref()
            .map_or("", |cs| cs.model_identifier.as_str())
    }

    /// The GUID of its modelDescription.
    pub fn guid(&self) -> &str {
        &self.0.import.model_description().guid
    }

    /// Every variable, in modelDescription order.
    pub fn variables(&self) -> &[Variable] {
        &self.0.variables
    }

    /// Variables of one causality, in modelDescription order.
    pub fn with_causality(&self, c: Causality) -> impl Iterator<Item = &Variable> {
        self.0.variables.iter().filter(move |v| v.causality == c)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Result<&Variable> {
        match self.0.by_name.get(name) {
            Some(i) => Ok(&self.0.variables[*i]),
            None => find(&[], self.model_identifier(), name),
        }
    }

    /// The value reference of Real variable `name`.
    pub fn vr(&self, name: &str) -> Result<u32> {
        real_vr(self.variable(name)?)
    }

    /// Value references of Real variables, in the given order.
    pub fn vrs<S: AsRef<str>>(&self, names: &[S]) -> Result<Vec<u32>> {
        names.iter().map(|n| self.vr(n.as_ref())).collect()
    }

    /// A new Co-Simulation instance called `name`; `logging_on` enables every log
    /// category (warnings and errors are always logged).
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<FmuSlave> {
        let (instance, since) =
            fmu_log::capture(|| self.0.import.instantiate_cs(name, false, logging_on));
        let instance = instance.map_err(|e| {
            let why = why(since).map_or(String::new(), |m| format!(": {m}"));
            Error::Load(format!(
                "fmi2Instantiate of {} as {name} failed ({e}){why}",
                self.model_identifier()
            ))
        })?;
        let cs = self.0.import.model_description().co_simulation.as_ref();
        Ok(FmuSlave {
            fmu: self.clone(),
            name: name.to_owned(),
            instance,
            time: 0.0,
            booleans: Vec::new(),
            strings: Vec::new(),
            kept: None,
            can_keep: cs.and_then(|cs| cs.can_get_and_set_fmu_state) == Some(true),
            can_vary: cs.and_then(|cs| cs.can_handle_variable_communication_step_size)
                == Some(true),
        })
    }
}

/// What an FMU logged during a call, as one text (`None`: nothing).
fn why(since: fmu_log::Since) -> Option<String> {
    let messages = since.messages();
    (!messages.is_empty()).then(|| messages.join("; "))
}

/// One Co-Simulation instance of an imported FMU.
pub struct FmuSlave {
    fmu: Fmu,
    name: String,
    instance: InstanceCS,
    time: f64,
    /// `fmi2Boolean` and C-string buffers, grown once to the largest call
    booleans: Vec<i32>,
    strings: Vec<CString>,
    /// [`Slave::keep_state`]'s one FMU state, updated in place
    kept: Option<FmuState>,
    /// `canGetAndSetFMUstate`, `canHandleVariableCommunicationStepSize`
    can_keep: bool,
    can_vary: bool,
}

/// Implements the by-value-reference calls of [`Slave`] as inherent methods too, so
/// code that holds an [`FmuSlave`] needs no trait import.
impl FmuSlave {
    /// The FMU it instantiates.
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The last communication point reached.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Runs one FMI call; a refusal becomes an [`Error::Call`] (or
    /// [`Error::Discarded`]) with what the FMU logged during it.
    fn call<T>(
        &mut self,
        what: impl FnOnce() -> String,
        f: impl FnOnce(&mut InstanceCS) -> Result<T, Fmi2Error>,
    ) -> Result<T> {
        let instance = &mut self.instance;
        let (r, since) = fmu_log::capture(|| f(instance));
        r.map_err(|e| match e {
            Fmi2Error::Discard => Error::Discarded {
                instance: self.name.clone(),
                call: what(),
                why: why(since),
            },
            e => Error::Call {
                instance: self.name.clone(),
                call: what(),
                status: e.to_string(),
                why: why(since),
            },
        })
    }

    /// `fmi2SetupExperiment(start, stop)` then `fmi2EnterInitializationMode`.
    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<()> {
        self.call(
            || "fmi2SetupExperiment/fmi2EnterInitializationMode".into(),
            |i| FmiInstance::enter_initialization_mode(i, None, start, stop),
        )?;
        self.time = start;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_init(&mut self) -> Result<()> {
        self.call(
            || "fmi2ExitInitializationMode".into(),
            FmiInstance::exit_initialization_mode,
        )?;
        Ok(())
    }

    /// `fmi2DoStep(t, h)`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        self.call(
            || format!("fmi2DoStep({t}, {h})"),
            |i| i.do_step(t, h, true),
        )?;
        self.time = t + h;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<()> {
        self.call(|| "fmi2Terminate".into(), FmiInstance::terminate)?;
        Ok(())
    }

    /// Sets Reals by value reference.
    pub fn set_reals(&mut self, vrs: &[u32], xs: &[f64]) -> Result<()> {
        self.call(|| format!("fmi2SetReal({vrs:?})"), |i| i.set_real(vrs, xs))?;
        Ok(())
    }

    /// Reads Reals by value reference.
    pub fn get_reals(&mut self, vrs: &[u32]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; vrs.len()];
        self.get_reals_into(vrs, &mut out)?;
        Ok(out)
    }

    /// Reads Reals by value reference into `out` (no allocation).
    pub fn get_reals_into(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        self.call(|| format!("fmi2GetReal({vrs:?})"), |i| i.get_real(vrs, out))?;
        Ok(())
    }

    /// Sets a variable of any type by name.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<()> {
        Slave::set(self, name, value)
    }

    /// Reads a variable of any type by name.
    pub fn get(&mut self, name: &str) -> Result<Value> {
        Slave::get(self, name)
    }

    /// Sets `name` from text, parsed according to its type.
    pub fn set_from_str(&mut self, name: &str, text: &str) -> Result<()> {
        Slave::set_from_str(self, name, text)
    }

    /// Sets the Real `name`.
    pub fn set_real(&mut self, name: &str, x: f64) -> Result<()> {
        Slave::set_real(self, name, x)
    }

    /// Reads the Real `name`.
    pub fn get_real(&mut self, name: &str) -> Result<f64> {
        Slave::get_real(self, name)
    }

    /// The serialized FMU state (`fmi2GetFMUstate` + `fmi2SerializeFMUstate`).
    pub fn save_state(&mut self) -> Result<Vec<u8>> {
        let state = self.call(|| "fmi2GetFMUstate".into(), |i| i.get_fmu_state())?;
        self.call(
            || "fmi2SerializeFMUstate".into(),
            |i| i.serialize_fmu_state(&state),
        )
    }

    /// Restores a serialized FMU state (`fmi2DeSerializeFMUstate` + `fmi2SetFMUstate`);
    /// `time` is the communication point it was saved at.
    pub fn restore_state(&mut self, bytes: &[u8], time: f64) -> Result<()> {
        let state = self.call(
            || "fmi2DeSerializeFMUstate".into(),
            |i| i.deserialize_fmu_state(bytes),
        )?;
        self.call(
            || "fmi2SetFMUstate".into(),
            |i| i.set_fmu_state(&state).ok(),
        )?;
        self.time = time;
        Ok(())
    }

    /// The underlying rust-fmi instance, for calls this wrapper does not cover.
    pub fn raw(&mut self) -> &mut InstanceCS {
        &mut self.instance
    }
}

impl Slave for FmuSlave {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn model_identifier(&self) -> &str {
        self.fmu.model_identifier()
    }
    fn guid(&self) -> &str {
        self.fmu.guid()
    }
    fn variables(&self) -> &[Variable] {
        self.fmu.variables()
    }
    fn variable(&self, name: &str) -> Result<&Variable> {
        self.fmu.variable(name)
    }
    fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<()> {
        FmuSlave::setup(self, start, stop)
    }
    fn exit_init(&mut self) -> Result<()> {
        FmuSlave::exit_init(self)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        FmuSlave::do_step(self, t, h)
    }
    fn terminate(&mut self) -> Result<()> {
        FmuSlave::terminate(self)
    }
    fn reset(&mut self) -> Result<()> {
        self.call(|| "fmi2Reset".into(), Common::reset)?;
        self.time = 0.0;
        Ok(())
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn set_reals(&mut self, vrs: &[u32], xs: &[f64]) -> Result<()> {
        FmuSlave::set_reals(self, vrs, xs)
    }
    fn get_reals_into(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        FmuSlave::get_reals_into(self, vrs, out)
    }
    fn set_integers(&mut self, vrs: &[u32], xs: &[i32]) -> Result<()> {
        self.call(
            || format!("fmi2SetInteger({vrs:?})"),
            |i| i.set_integer(vrs, xs),
        )?;
        Ok(())
    }
    fn get_integers_into(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        self.call(
            || format!("fmi2GetInteger({vrs:?})"),
            |i| i.get_integer(vrs, out),
        )?;
        Ok(())
    }
    fn set_booleans(&mut self, vrs: &[u32], xs: &[bool]) -> Result<()> {
        let mut bools = std::mem::take(&mut self.booleans);
        let r = self.call(
            || format!("fmi2SetBoolean({vrs:?})"),
            |i| i.set_boolean(vrs, to_fmi2_booleans(&mut bools, xs)),
        );
        self.booleans = bools;
        r?;
        Ok(())
    }
    fn get_booleans_into(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<()> {
        let mut bools = std::mem::take(&mut self.booleans);
        bools.resize(vrs.len(), 0);
        let r = self.call(
            || format!("fmi2GetBoolean({vrs:?})"),
            |i| i.get_boolean(vrs, &mut bools),
        );
        from_fmi2_booleans(&bools, out);
        self.booleans = bools;
        r?;
        Ok(())
    }
    fn set_strings(&mut self, vrs: &[u32], xs: &[&str]) -> Result<()> {
        let cs = xs
            .iter()
            .map(|x| CString::new(*x))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| Error::Variable(format!("fmi2SetString({vrs:?}): a NUL byte")))?;
        self.call(
            || format!("fmi2SetString({vrs:?})"),
            |i| i.set_string(vrs, &cs),
        )?;
        Ok(())
    }
    fn get_strings_into(&mut self, vrs: &[u32], out: &mut [String]) -> Result<()> {
        let mut strings = std::mem::take(&mut self.strings);
        strings.resize(vrs.len(), CString::default());
        let r = self.call(
            || format!("fmi2GetString({vrs:?})"),
            |i| i.get_string(vrs, &mut strings),
        );
        self.strings = strings;
        r?;
        for (o, s) in out.iter_mut().zip(&self.strings) {
            *o = s.to_string_lossy().into_owned();
        }
        Ok(())
    }
    fn save_state(&mut self) -> Result<Vec<u8>> {
        FmuSlave::save_state(self)
    }
    fn restore_state(&mut self, bytes: &[u8], time: f64) -> Result<()> {
        FmuSlave::restore_state(self, bytes, time)
    }
    fn can_keep_state(&self) -> bool {
        self.can_keep
    }
    fn can_vary_step(&self) -> bool {
        self.can_vary
    }
    fn keep_state(&mut self) -> Result<()> {
        match self.kept.take() {
            // rust-fmi keeps every state it made until the instance is freed: make one
            None => {
                let state = self.call(|| "fmi2GetFMUstate".into(), |i| i.get_fmu_state())?;
                self.kept = Some(state);
            }
            Some(state) => {
                let r = self.call(
                    || "fmi2GetFMUstate".into(),
                    |i| i.update_fmu_state(&state).ok(),
                );
                self.kept = Some(state);
                r?;
            }
        }
        Ok(())
    }
    fn restore_kept(&mut self, time: f64) -> Result<()> {
        let Some(state) = self.kept.take() else {
            return Err(Error::Experiment(format!(
                "{}: no FMU state kept to restore",
                self.name
            )));
        };
        let r = self.call(
            || "fmi2SetFMUstate".into(),
            |i| i.set_fmu_state(&state).ok(),
        );
        self.kept = Some(state);
        r?;
        self.time = time;
        Ok(())
    }
}

impl std::fmt::Debug for FmuSlave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FmuSlave({} of {})",
            self.name,
            self.fmu.model_identifier()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_the_variable_or_its_declared_type() {
        let xml = r#"<fmiModelDescription><TypeDefinitions>
            <SimpleType name="Torque"><Real unit="N.m"/></SimpleType></TypeDefinitions>
            <ModelVariables>
            <ScalarVariable name="x" valueReference="0"><Real unit="m"/></ScalarVariable>
            <ScalarVariable name="tau" valueReference="1"><Real declaredType="Torque"/></ScalarVariable>
            <ScalarVariable name="k" valueReference="2"><Real/></ScalarVariable>
            <ScalarVariable name="n" valueReference="3"><Integer/></ScalarVariable>
            </ModelVariables></fmiModelDescription>"#;
        let u = real_units(xml).unwrap();
        assert_eq!(u["x"], "m");
        assert_eq!(u["tau"], "N.m");
        assert!(!u.contains_key("k") && !u.contains_key("n"));
    }
}
