//! The slave trait: what the masters need of one FMI 2.0 Co-Simulation instance,
//! whichever backend runs it ([`crate::fmu`]: an imported `.fmu`; [`crate::local`]: an
//! `fmi_layer` model in this process).

use crate::{Error, Result};

/// The causality of a variable (the modelDescription's, as rust-fmi reads it).
pub use fmi::fmi2::schema::Causality;

/// The type of a variable (an `Enumeration` counts as an Integer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// `fmi2Real`
    Real,
    /// `fmi2Integer` (and enumerations)
    Integer,
    /// `fmi2Boolean`
    Boolean,
    /// `fmi2String`
    String,
}

/// A value of any FMI type.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// a Real
    Real(f64),
    /// an Integer
    Integer(i32),
    /// a Boolean
    Boolean(bool),
    /// a String
    String(String),
}

impl Value {
    /// The type of this value.
    pub fn kind(&self) -> Kind {
        match self {
            Self::Real(_) => Kind::Real,
            Self::Integer(_) => Kind::Integer,
            Self::Boolean(_) => Kind::Boolean,
            Self::String(_) => Kind::String,
        }
    }

    /// Parses `text` as a value of type `kind` (`NAME=VALUE` arguments); Booleans
    /// are `true`/`false`/`1`/`0`; an [`Error::Variable`] says why `text` is not one.
    pub fn parse(kind: Kind, text: &str) -> Result<Self> {
        let bad = |what: &str| Error::Variable(format!("{text:?} is not {what}"));
        Ok(match kind {
            Kind::Real => Self::Real(text.parse().map_err(|_| bad("a number"))?),
            Kind::Integer => Self::Integer(text.parse().map_err(|_| bad("an integer"))?),
            Kind::Boolean => Self::Boolean(match text {
                "1" | "true" => true,
                "0" | "false" => false,
                _ => return Err(bad("a Boolean (true/false/1/0)")),
            }),
            Kind::String => Self::String(text.to_owned()),
        })
    }
}

/// A variable of the modelDescription.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// its FMI name
    pub name: String,
    /// its value reference
    pub vr: u32,
    /// its type
    pub kind: Kind,
    /// its causality
    pub causality: Causality,
    /// its unit (Reals only; `None`: dimensionless or undeclared)
    pub unit: Option<String>,
    /// its description
    pub description: String,
}

/// The variable called `name` in `variables`, or an error naming the model.
pub(crate) fn find<'a>(variables: &'a [Variable], model: &str, name: &str) -> Result<&'a Variable> {
    variables
        .iter()
        .find(|v| v.name == name)
        .ok_or_else(|| Error::Variable(format!("{model} has no variable {name}")))
}

/// The value reference of `v`, which must be a Real.
pub(crate) fn real_vr(v: &Variable) -> Result<u32> {
    if v.kind != Kind::Real {
        return Err(Error::Variable(format!(
            "{} is a {:?}, not a Real",
            v.name, v.kind
        )));
    }
    Ok(v.vr)
}

/// `xs` as `fmi2Boolean`s in `buf` (kept by the slave: no allocation once grown).
pub(crate) fn to_fmi2_booleans<'a>(buf: &'a mut Vec<i32>, xs: &[bool]) -> &'a [i32] {
    buf.clear();
    buf.extend(xs.iter().map(|x| i32::from(*x)));
    buf
}

/// Copies `fmi2Boolean`s read into `buf` to `out`.
pub(crate) fn from_fmi2_booleans(buf: &[i32], out: &mut [bool]) {
    for (o, b) in out.iter_mut().zip(buf) {
        *o = *b != 0;
    }
}

/// One FMI 2.0 Co-Simulation instance. The array calls take value references and
/// allocate nothing (what the masters use per step); the by-name calls look the
/// variable up first (for setup and tests).
///
/// Life cycle, as FMI 2.0 section 4.2.4: [`Slave::setup`] (setup experiment and
/// enter initialization mode), start values, [`Slave::exit_init`], then
/// [`Slave::do_step`] per communication step, [`Slave::terminate`]; [`Slave::reset`]
/// returns to the instantiated state.
pub trait Slave {
    /// The instance name (by default also its name in a [`crate::System`], the prefix
    /// of the recorder's columns).
    fn instance_name(&self) -> &str;
    /// The FMU's model identifier.
    fn model_identifier(&self) -> &str;
    /// The FMU's GUID.
    fn guid(&self) -> &str;
    /// Every variable, in modelDescription order.
    fn variables(&self) -> &[Variable];

    /// The variable called `name`.
    fn variable(&self, name: &str) -> Result<&Variable> {
        find(self.variables(), self.model_identifier(), name)
    }

    /// The value reference of the Real variable `name`.
    fn vr(&self, name: &str) -> Result<u32> {
        real_vr(self.variable(name)?)
    }

    /// `fmi2SetupExperiment(start, stop)` then `fmi2EnterInitializationMode`.
    fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<()>;
    /// `fmi2ExitInitializationMode`.
    fn exit_init(&mut self) -> Result<()>;
    /// `fmi2DoStep(t, h)`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<()>;
    /// `fmi2Terminate`.
    fn terminate(&mut self) -> Result<()>;
    /// `fmi2Reset`.
    fn reset(&mut self) -> Result<()>;
    /// The last communication point reached.
    fn time(&self) -> f64;

    /// `fmi2SetReal`.
    fn set_reals(&mut self, vrs: &[u32], xs: &[f64]) -> Result<()>;
    /// `fmi2GetReal` into `out`.
    fn get_reals_into(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()>;
    /// `fmi2SetInteger`.
    fn set_integers(&mut self, vrs: &[u32], xs: &[i32]) -> Result<()>;
    /// `fmi2GetInteger` into `out`.
    fn get_integers_into(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()>;
    /// `fmi2SetBoolean`.
    fn set_booleans(&mut self, vrs: &[u32], xs: &[bool]) -> Result<()>;
    /// `fmi2GetBoolean` into `out`.
    fn get_booleans_into(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<()>;
    /// `fmi2SetString`.
    fn set_strings(&mut self, vrs: &[u32], xs: &[&str]) -> Result<()>;
    /// `fmi2GetString` into `out`.
    fn get_strings_into(&mut self, vrs: &[u32], out: &mut [String]) -> Result<()>;

    /// The serialized FMU state (`fmi2GetFMUstate` + `fmi2SerializeFMUstate`).
    fn save_state(&mut self) -> Result<Vec<u8>>;
    /// Restores a serialized FMU state; `time` is the communication point it was
    /// saved at.
    fn restore_state(&mut self, bytes: &[u8], time: f64) -> Result<()>;

    /// Whether [`Slave::keep_state`] and [`Slave::restore_kept`] work
    /// (`canGetAndSetFMUstate`).
    fn can_keep_state(&self) -> bool;
    /// Whether the slave takes communication steps of other sizes than the
    /// experiment's (`canHandleVariableCommunicationStepSize`).
    fn can_vary_step(&self) -> bool;
    /// `fmi2GetFMUstate` into the slave's one kept state (made on the first call,
    /// updated in place afterwards): what [`Slave::restore_kept`] goes back to.
    fn keep_state(&mut self) -> Result<()>;
    /// `fmi2SetFMUstate` of the state kept by [`Slave::keep_state`] at communication
    /// point `time`.
    fn restore_kept(&mut self, time: f64) -> Result<()>;

    /// Sets a variable of any type by name.
    fn set(&mut self, name: &str, value: &Value) -> Result<()> {
        let v = self.variable(name)?;
        let (vr, kind) = (v.vr, v.kind);
        match (kind, value) {
            (Kind::Real, Value::Real(x)) => self.set_reals(&[vr], &[*x]),
            (Kind::Integer, Value::Integer(x)) => self.set_integers(&[vr], &[*x]),
            (Kind::Boolean, Value::Boolean(x)) => self.set_booleans(&[vr], &[*x]),
            (Kind::String, Value::String(x)) => self.set_strings(&[vr], &[x]),
            (kind, value) => Err(Error::Variable(format!(
                "{name} is a {kind:?}; cannot set it to {value:?}"
            ))),
        }
    }

    /// Reads a variable of any type by name.
    fn get(&mut self, name: &str) -> Result<Value> {
        let v = self.variable(name)?;
        let (vr, kind) = (v.vr, v.kind);
        Ok(match kind {
            Kind::Real => {
                let mut x = [0.0];
                self.get_reals_into(&[vr], &mut x)?;
                Value::Real(x[0])
            }
            Kind::Integer => {
                let mut x = [0];
                self.get_integers_into(&[vr], &mut x)?;
                Value::Integer(x[0])
            }
            Kind::Boolean => {
                let mut x = [false];
                self.get_booleans_into(&[vr], &mut x)?;
                Value::Boolean(x[0])
            }
            Kind::String => {
                let mut x = [String::new()];
                self.get_strings_into(&[vr], &mut x)?;
                Value::String(std::mem::take(&mut x[0]))
            }
        })
    }

    /// Sets `name` from text, parsed according to its type (`NAME=VALUE` arguments).
    fn set_from_str(&mut self, name: &str, text: &str) -> Result<()> {
        let kind = self.variable(name)?.kind;
        let value =
            Value::parse(kind, text).map_err(|e| Error::Variable(format!("{name}: {e}")))?;
        self.set(name, &value)
    }

    /// Sets the Real `name`.
    fn set_real(&mut self, name: &str, x: f64) -> Result<()> {
        let vr = self.vr(name)?;
        self.set_reals(&[vr], &[x])
    }

    /// Reads the Real `name`.
    fn get_real(&mut self, name: &str) -> Result<f64> {
        let vr = self.vr(name)?;
        let mut x = [0.0];
        self.get_reals_into(&[vr], &mut x)?;
        Ok(x[0])
    }
}
