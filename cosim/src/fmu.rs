//! The master's view of an FMU, on top of rust-fmi (`fmi` crate, FMI 2.0 CS): load
//! an `.fmu` as any outside tool does (unzip, read the modelDescription, load the
//! binary), instantiate Co-Simulation slaves, and get/set variables by name.
//!
//! ```no_run
//! # fn main() -> anyhow::Result<()> {
//! use nhwmm_tools::fmu::Fmu;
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

use crate::master_log;
use anyhow::{anyhow, bail, Context, Result};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::fmi2::Fmi2Error;
use fmi::traits::{FmiImport, FmiInstance, FmiStatus};
use std::collections::HashMap;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

/// A variable of the modelDescription.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub description: String,
}

/// A value of any FMI type.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// A value as text: numbers in their shortest exact form, strings quoted.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::Real(x) => crate::table::fmt_f64(*x),
        Value::Integer(x) => x.to_string(),
        Value::Boolean(x) => x.to_string(),
        Value::String(x) => format!("{x:?}"),
    }
}

struct Inner {
    path: PathBuf,
    import: Fmi2Import,
    variables: Vec<Variable>,
    by_name: HashMap<String, usize>,
}

/// A loaded FMU (unzipped into a temporary directory that lives as long as it does).
#[derive(Clone)]
pub struct Fmu(Arc<Inner>);

impl Fmu {
    /// Unzips and reads `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let import: Fmi2Import = fmi::import::from_path(path)
            .with_context(|| format!("cannot import {}", path.display()))?;
        let md = import.model_description();
        if md.co_simulation.is_none() {
            bail!("{} has no Co-Simulation interface", path.display());
        }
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

    pub fn path(&self) -> &Path {
        &self.0.path
    }

    pub fn model_identifier(&self) -> &str {
        self.0
            .import
            .model_description()
            .co_simulation
            .as_ref()
            .map_or("", |cs| cs.model_identifier.as_str())
    }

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

    pub fn variable(&self, name: &str) -> Result<&Variable> {
        self.0
            .by_name
            .get(name)
            .map(|i| &self.0.variables[*i])
            .ok_or_else(|| anyhow!("{} has no variable {name}", self.model_identifier()))
    }

    /// The value reference of Real variable `name`.
    pub fn vr(&self, name: &str) -> Result<u32> {
        let v = self.variable(name)?;
        if v.kind != Kind::Real {
            bail!("{name} is a {:?}, not a Real", v.kind);
        }
        Ok(v.vr)
    }

    /// Value references of Real variables, in the given order.
    pub fn vrs<S: AsRef<str>>(&self, names: &[S]) -> Result<Vec<u32>> {
        names.iter().map(|n| self.vr(n.as_ref())).collect()
    }

    /// A new Co-Simulation instance called `name`; `logging_on` enables every log
    /// category (warnings and errors are always logged).
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<Slave> {
        let instance = self
            .0
            .import
            .instantiate_cs(name, false, logging_on)
            .map_err(|e| {
                let why = master_log::take_last(name).map_or(String::new(), |m| format!(": {m}"));
                anyhow!(
                    "fmi2Instantiate of {} as {name} failed ({e}){why}",
                    self.model_identifier()
                )
            })?;
        Ok(Slave {
            fmu: self.clone(),
            name: name.to_owned(),
            instance,
            time: 0.0,
        })
    }
}

/// One Co-Simulation instance.
pub struct Slave {
    fmu: Fmu,
    name: String,
    instance: InstanceCS,
    time: f64,
}

impl Slave {
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// The last communication point reached.
    pub fn time(&self) -> f64 {
        self.time
    }

    fn check<T>(&self, what: impl FnOnce() -> String, r: Result<T, Fmi2Error>) -> Result<T> {
        r.map_err(|e| {
            let why = master_log::take_last(&self.name).map_or(String::new(), |m| format!(": {m}"));
            anyhow!("{}: {} returned {e}{why}", self.name, what())
        })
    }

    /// `fmi2SetupExperiment(start, stop)` then `fmi2EnterInitializationMode`.
    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<()> {
        let r = FmiInstance::enter_initialization_mode(&mut self.instance, None, start, stop);
        self.check(
            || "fmi2SetupExperiment/fmi2EnterInitializationMode".into(),
            r,
        )?;
        self.time = start;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_init(&mut self) -> Result<()> {
        let r = FmiInstance::exit_initialization_mode(&mut self.instance);
        self.check(|| "fmi2ExitInitializationMode".into(), r)?;
        Ok(())
    }

    /// `fmi2DoStep(t, h)`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        let r = self.instance.do_step(t, h, true);
        self.check(|| format!("fmi2DoStep({t}, {h})"), r)?;
        self.time = t + h;
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<()> {
        let r = FmiInstance::terminate(&mut self.instance);
        self.check(|| "fmi2Terminate".into(), r)?;
        Ok(())
    }

    /// Sets Reals by value reference.
    pub fn set_reals(&mut self, vrs: &[u32], xs: &[f64]) -> Result<()> {
        let r = self.instance.set_real(vrs, xs);
        self.check(|| format!("fmi2SetReal({vrs:?})"), r)?;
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
        let r = self.instance.get_real(vrs, out);
        self.check(|| format!("fmi2GetReal({vrs:?})"), r)?;
        Ok(())
    }

    /// Reads Booleans (as `fmi2Boolean`, 0 or 1) by value reference into `out`.
    pub fn get_booleans_into(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        let r = self.instance.get_boolean(vrs, out);
        self.check(|| format!("fmi2GetBoolean({vrs:?})"), r)?;
        Ok(())
    }

    /// Reads Integers by value reference into `out`.
    pub fn get_integers_into(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        let r = self.instance.get_integer(vrs, out);
        self.check(|| format!("fmi2GetInteger({vrs:?})"), r)?;
        Ok(())
    }

    pub fn set_real(&mut self, name: &str, x: f64) -> Result<()> {
        let vr = self.fmu.vr(name)?;
        let r = self.instance.set_real(&[vr], &[x]);
        self.check(|| format!("fmi2SetReal({name} = {x})"), r)?;
        Ok(())
    }

    pub fn get_real(&mut self, name: &str) -> Result<f64> {
        let vr = self.fmu.vr(name)?;
        let mut x = [0.0];
        let r = self.instance.get_real(&[vr], &mut x);
        self.check(|| format!("fmi2GetReal({name})"), r)?;
        Ok(x[0])
    }

    /// Sets a variable of any type by name.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<()> {
        let v = self.fmu.variable(name)?.clone();
        let r = match (v.kind, value) {
            (Kind::Real, Value::Real(x)) => self.instance.set_real(&[v.vr], &[*x]).map(|_| ()),
            (Kind::Integer, Value::Integer(x)) => {
                self.instance.set_integer(&[v.vr], &[*x]).map(|_| ())
            }
            (Kind::Boolean, Value::Boolean(x)) => {
                self.instance.set_boolean(&[v.vr], &[*x as i32]).map(|_| ())
            }
            (Kind::String, Value::String(x)) => {
                let c = CString::new(x.as_str()).context("string with a NUL byte")?;
                self.instance.set_string(&[v.vr], &[c])
            }
            (kind, value) => bail!("{name} is a {kind:?}; cannot set it to {value:?}"),
        };
        self.check(|| format!("fmi2Set{:?}({name} = {value:?})", v.kind), r)
    }

    /// Reads a variable of any type by name.
    pub fn get(&mut self, name: &str) -> Result<Value> {
        let v = self.fmu.variable(name)?.clone();
        let what = || format!("fmi2Get{:?}({name})", v.kind);
        Ok(match v.kind {
            Kind::Real => {
                let mut x = [0.0];
                let r = self.instance.get_real(&[v.vr], &mut x);
                self.check(what, r)?;
                Value::Real(x[0])
            }
            Kind::Integer => {
                let mut x = [0];
                let r = self.instance.get_integer(&[v.vr], &mut x);
                self.check(what, r)?;
                Value::Integer(x[0])
            }
            Kind::Boolean => {
                let mut x = [0];
                let r = self.instance.get_boolean(&[v.vr], &mut x);
                self.check(what, r)?;
                Value::Boolean(x[0] != 0)
            }
            Kind::String => {
                let mut x = [CString::default()];
                let r = self.instance.get_string(&[v.vr], &mut x);
                self.check(what, r)?;
                Value::String(x[0].to_string_lossy().into_owned())
            }
        })
    }

    /// Sets `name` from text, parsed according to its type (`NAME=VALUE` arguments).
    pub fn set_from_str(&mut self, name: &str, text: &str) -> Result<()> {
        let kind = self.fmu.variable(name)?.kind;
        let value = match kind {
            Kind::Real => Value::Real(
                text.parse()
                    .with_context(|| format!("{name}: {text:?} is not a number"))?,
            ),
            Kind::Integer => Value::Integer(
                text.parse()
                    .with_context(|| format!("{name}: {text:?} is not an integer"))?,
            ),
            Kind::Boolean => Value::Boolean(match text {
                "1" | "true" => true,
                "0" | "false" => false,
                _ => bail!("{name}: {text:?} is not a Boolean (true/false/1/0)"),
            }),
            Kind::String => Value::String(text.to_owned()),
        };
        self.set(name, &value)
    }

    /// The serialized FMU state (`fmi2GetFMUstate` + `fmi2SerializeFMUstate`).
    pub fn save_state(&mut self) -> Result<Vec<u8>> {
        let state = self.instance.get_fmu_state();
        let state = self.check(|| "fmi2GetFMUstate".into(), state)?;
        let r = self.instance.serialize_fmu_state(&state);
        self.check(|| "fmi2SerializeFMUstate".into(), r)
    }

    /// Restores a serialized FMU state (`fmi2DeSerializeFMUstate` + `fmi2SetFMUstate`);
    /// `time` is the communication point it was saved at.
    pub fn restore_state(&mut self, bytes: &[u8], time: f64) -> Result<()> {
        let state = self.instance.deserialize_fmu_state(bytes);
        let state = self.check(|| "fmi2DeSerializeFMUstate".into(), state)?;
        let r = self.instance.set_fmu_state(&state).ok();
        self.check(|| "fmi2SetFMUstate".into(), r.map(|_| ()))?;
        self.time = time;
        Ok(())
    }

    /// The underlying rust-fmi instance, for calls this wrapper does not cover.
    pub fn raw(&mut self) -> &mut InstanceCS {
        &mut self.instance
    }
}

impl std::fmt::Debug for Slave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Slave({} of {})", self.name, self.fmu.model_identifier())
    }
}
