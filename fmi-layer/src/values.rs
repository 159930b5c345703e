//! The values of all variables of one instance, indexed by value reference
//! (`vr` = position in the model's declaration table), with the FMI 2.0 rules for
//! who may set what when.

use crate::declare::{BoolVar, IntVar, RealVar, StrVar};
use crate::machine::Phase;
use model_description::{Causality, Initial, ModelInfo, Start, VarDecl, VarType, Variability};
use serde::{Deserialize, Serialize};

/// One variable's current value.
///
/// `repr(u8)`: an explicit tag byte. Without it the tag hides in the niche of the
/// String's capacity, and every read, write, backup and scan of a value decodes
/// it first (several instructions per value on the per-step path).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[repr(u8)]
pub enum Value {
    /// An fmi2Real.
    Real(f64),
    /// An fmi2Integer.
    Integer(i32),
    /// An fmi2Boolean, as a Rust `bool`.
    Boolean(bool),
    /// An fmi2String, owned.
    String(String),
}

impl Clone for Value {
    fn clone(&self) -> Self {
        match self {
            Self::Real(x) => Self::Real(*x),
            Self::Integer(x) => Self::Integer(*x),
            Self::Boolean(x) => Self::Boolean(*x),
            Self::String(x) => Self::String(x.clone()),
        }
    }

    /// Reuses a String's buffer, so the layer's per-step backup allocates nothing.
    #[inline]
    fn clone_from(&mut self, source: &Self) {
        match (self, source) {
            // same type (every step): a plain copy, no drop of the old value
            (Self::Real(a), Self::Real(b)) => *a = *b,
            (Self::Integer(a), Self::Integer(b)) => *a = *b,
            (Self::Boolean(a), Self::Boolean(b)) => *a = *b,
            (Self::String(a), Self::String(b)) => a.clone_from(b),
            (a, b) => *a = b.clone(),
        }
    }
}

impl Value {
    fn of_type(ty: VarType, start: Option<Start>) -> Self {
        match (ty, start) {
            (_, Some(Start::Real(x))) => Self::Real(x),
            (_, Some(Start::Integer(x))) => Self::Integer(x),
            (_, Some(Start::Boolean(x))) => Self::Boolean(x),
            (_, Some(Start::String(x))) => Self::String(x.to_owned()),
            (VarType::Real, None) => Self::Real(0.0),
            (VarType::Integer, None) => Self::Integer(0),
            (VarType::Boolean, None) => Self::Boolean(false),
            (VarType::String, None) => Self::String(String::new()),
        }
    }

    #[inline]
    fn var_type(&self) -> VarType {
        match self {
            Self::Real(_) => VarType::Real,
            Self::Integer(_) => VarType::Integer,
            Self::Boolean(_) => VarType::Boolean,
            Self::String(_) => VarType::String,
        }
    }
}

/// Every variable's value; the model reads parameters and inputs and writes
/// outputs here, the FMI getters and setters go through [`check_set`].
///
/// Stored by type: the Reals as plain numbers in one array indexed by value
/// reference (NaN at the other types), so a run of Reals is one slice (the per-step
/// backup copies it, the scan reads it, without a tag per value); every value's
/// type, and the value of every non-Real, in a second array (a Real's slot there
/// holds `Value::Real(NaN)`, a marker whose number is never read). Serialized as
/// the list of [`Value`]s (FMU states).
#[derive(Debug)]
pub struct Values {
    reals: Vec<f64>,
    rest: Vec<Value>,
}

impl Clone for Values {
    fn clone(&self) -> Self {
        Self {
            reals: self.reals.clone(),
            rest: self.rest.clone(),
        }
    }

    /// Element by element, reusing buffers (see [`Value::clone_from`]).
    fn clone_from(&mut self, source: &Self) {
        self.reals.clone_from(&source.reals);
        self.rest.clone_from(&source.rest);
    }
}

/// The serialized form of [`Values`]: every value in value-reference order.
#[derive(Serialize, Deserialize)]
#[serde(rename = "Values")]
struct Wire(Vec<Value>);

impl Serialize for Values {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Wire(self.iter().collect()).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Values {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Wire::deserialize(d).map(|w| Self::from_list(w.0))
    }
}

impl PartialEq for Values {
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl Values {
    /// The start values of the declaration.
    pub fn from_starts(info: &ModelInfo) -> Self {
        Self::from_list(
            info.variables
                .iter()
                .map(|v| Value::of_type(v.ty, v.start))
                .collect(),
        )
    }

    /// From every value in value-reference order.
    fn from_list(list: Vec<Value>) -> Self {
        let reals = list
            .iter()
            .map(|v| match v {
                Value::Real(x) => *x,
                _ => f64::NAN,
            })
            .collect();
        let rest = list
            .into_iter()
            .map(|v| match v {
                Value::Real(_) => Value::Real(f64::NAN),
                v => v,
            })
            .collect();
        Self { reals, rest }
    }

    /// The number of variables.
    pub fn len(&self) -> usize {
        self.rest.len()
    }

    /// Whether the model declares no variable.
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// Whether these values fit `info` (same count, same types): guards restored states.
    pub fn matches(&self, info: &ModelInfo) -> bool {
        self.rest.len() == info.variables.len()
            && self
                .rest
                .iter()
                .zip(&info.variables)
                .all(|(v, d)| v.var_type() == d.ty)
    }

    /// The Real at `var`: a model passes its typed handle ([`crate::declare::Var`]),
    /// so reading an Integer as a Real does not compile.
    #[inline]
    pub fn real(&self, var: RealVar) -> f64 {
        // NaN at the other types, by construction
        self.reals
            .get(var.vr() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    }

    /// The Integer at `var`.
    pub fn integer(&self, var: IntVar) -> i32 {
        match self.rest.get(var.vr() as usize) {
            Some(Value::Integer(x)) => *x,
            _ => 0,
        }
    }

    /// The Boolean at `var`.
    pub fn boolean(&self, var: BoolVar) -> bool {
        matches!(self.rest.get(var.vr() as usize), Some(Value::Boolean(true)))
    }

    /// The String at `var`.
    pub fn string(&self, var: StrVar) -> &str {
        match self.rest.get(var.vr() as usize) {
            Some(Value::String(s)) => s,
            _ => "",
        }
    }

    /// Writes the Real at `var`.
    #[inline]
    pub fn set_real(&mut self, var: RealVar, x: f64) {
        let vr = var.vr() as usize;
        let n = self.rest.len();
        if let Some(Value::Real(_)) = self.rest.get(vr) {
            // vr < n = the length of both: no second check
            self.reals[..n][vr] = x;
        }
    }

    /// The `N` Reals from `first` on: a run of Real fields of a derived block, which
    /// the declaration numbers consecutively (so no per-value type check: handles
    /// come from the declaration only); NaN if the run lies outside the values.
    #[doc(hidden)]
    #[inline]
    pub fn real_run<const N: usize>(&self, first: RealVar) -> [f64; N] {
        let at = first.vr() as usize;
        match self.reals.get(at..at + N) {
            Some(run) => {
                debug_assert!(self.rest[at..at + N]
                    .iter()
                    .all(|v| matches!(v, Value::Real(_))));
                std::array::from_fn(|i| run[i])
            }
            None => [f64::NAN; N],
        }
    }

    /// Writes the run of `N` Reals from `first` on (see [`Self::real_run`]).
    #[doc(hidden)]
    #[inline]
    pub fn set_real_run<const N: usize>(&mut self, first: RealVar, xs: [f64; N]) {
        let at = first.vr() as usize;
        if let Some(run) = self.reals.get_mut(at..at + N) {
            debug_assert!(self.rest[at..at + N]
                .iter()
                .all(|v| matches!(v, Value::Real(_))));
            run.copy_from_slice(&xs);
        }
    }

    /// Writes the Real at `vr`, which the caller knows is declared a Real: the values
    /// keep their declared types ([`Self::matches`]), so no type check is needed
    /// (nothing is written past the end).
    #[inline]
    pub(crate) fn set_declared_real(&mut self, vr: u32, x: f64) {
        if let Some(slot) = self.reals.get_mut(vr as usize) {
            *slot = x;
        }
    }

    /// Writes the Integer at `var`.
    pub fn set_integer(&mut self, var: IntVar, x: i32) {
        self.set_integer_at(var.vr(), x);
    }

    /// Writes the Boolean at `var`.
    pub fn set_boolean(&mut self, var: BoolVar, x: bool) {
        self.set_boolean_at(var.vr(), x);
    }

    /// Writes the String at `var`.
    pub fn set_string(&mut self, var: StrVar, x: &str) {
        self.set_string_at(var.vr(), x);
    }

    /// Writes the Real at `vr` (the FMI side's untyped value reference; nothing at
    /// another type).
    pub(crate) fn set_real_at(&mut self, vr: u32, x: f64) {
        self.set_real(RealVar::declared_at(vr), x);
    }

    /// Writes the Integer at `vr` (nothing at another type).
    pub(crate) fn set_integer_at(&mut self, vr: u32, x: i32) {
        if let Some(slot @ Value::Integer(_)) = self.rest.get_mut(vr as usize) {
            *slot = Value::Integer(x);
        }
    }

    /// Writes the Boolean at `vr` (nothing at another type).
    pub(crate) fn set_boolean_at(&mut self, vr: u32, x: bool) {
        if let Some(slot @ Value::Boolean(_)) = self.rest.get_mut(vr as usize) {
            *slot = Value::Boolean(x);
        }
    }

    /// Writes the String at `vr` (nothing at another type).
    pub(crate) fn set_string_at(&mut self, vr: u32, x: &str) {
        if let Some(Value::String(s)) = self.rest.get_mut(vr as usize) {
            x.clone_into(s);
        }
    }

    /// Whether `vr` exists and holds a value of type `ty`; the same as its
    /// declaration having that type (the values are built from the declaration and
    /// keep their types: [`Self::matches`] guards restored states).
    #[inline]
    pub(crate) fn has_type(&self, vr: u32, ty: VarType) -> bool {
        self.rest
            .get(vr as usize)
            .is_some_and(|v| v.var_type() == ty)
    }

    /// The Real at `vr`, `None` if `vr` is not a Real.
    #[inline]
    pub(crate) fn real_at(&self, vr: u32) -> Option<f64> {
        match self.rest.get(vr as usize) {
            Some(Value::Real(_)) => self.reals.get(vr as usize).copied(),
            _ => None,
        }
    }

    /// Reads the Reals at `vrs` into `out` in one pass; false if one `vr` is not a
    /// Real or not below `eager` (the variables computed when read sit from there
    /// on; the slots before it are filled).
    #[inline]
    pub(crate) fn reals_into(&self, vrs: &[u32], out: &mut [f64], eager: usize) -> bool {
        // one length for both: a single bounds check per value
        let n = eager;
        let (reals, rest) = (&self.reals[..n], &self.rest[..n]);
        let mut ok = true;
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            let vr = *vr as usize;
            match rest.get(vr) {
                Some(Value::Real(_)) => *slot = reals[vr],
                _ => ok = false,
            }
        }
        ok
    }

    /// The value at `vr` if it is not a Real (a Real's slot holds only a marker:
    /// [`Self::real_at`]).
    #[inline]
    pub(crate) fn other_at(&self, vr: u32) -> Option<&Value> {
        self.rest
            .get(vr as usize)
            .filter(|v| !matches!(v, Value::Real(_)))
    }

    /// Every value in value-reference order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = Value> + '_ {
        self.rest.iter().zip(&self.reals).map(|(v, x)| match v {
            Value::Real(_) => Value::Real(*x),
            v => v.clone(),
        })
    }

    /// Copies the values at `written` into `out`: the Reals as slices, the Booleans
    /// as flags (a run of consecutive values at a time, no per-value index or bounds
    /// check), the others reusing their buffers; after the first step it allocates
    /// nothing.
    pub(crate) fn save_into(&self, written: &StepWritten, out: &mut StepBackup) {
        if out.reals.len() != written.real_count {
            out.reals.resize(written.real_count, 0.0);
        }
        let mut k = 0;
        for run in &written.real_runs {
            out.reals[k..k + run.len()].copy_from_slice(&self.reals[run.clone()]);
            k += run.len();
        }
        save_runs(
            &self.rest,
            (&written.bool_runs, written.bool_count),
            &mut out.bools,
            |v, o| {
                if let Value::Boolean(x) = v {
                    *o = *x;
                }
            },
        );
        if out.others.len() != written.others.len() {
            out.others = written
                .others
                .iter()
                .map(|vr| self.rest[*vr as usize].clone())
                .collect();
            return;
        }
        for (o, vr) in out.others.iter_mut().zip(&written.others) {
            copy_value(o, &self.rest[*vr as usize]);
        }
    }

    /// Puts back what [`Self::save_into`] saved from the same `written`.
    pub(crate) fn restore_from(&mut self, written: &StepWritten, saved: &StepBackup) {
        let mut k = 0;
        for run in &written.real_runs {
            self.reals[run.clone()].copy_from_slice(&saved.reals[k..k + run.len()]);
            k += run.len();
        }
        restore_runs(&mut self.rest, &written.bool_runs, &saved.bools, |v, x| {
            if let Value::Boolean(y) = v {
                *y = x;
            }
        });
        for (vr, v) in written.others.iter().zip(&saved.others) {
            copy_value(&mut self.rest[*vr as usize], v);
        }
    }

    /// Whether every Real at `written` is finite: the per-step scan, without a
    /// branch per value: `x * 0` is zero for a finite `x` and NaN for an infinite
    /// or NaN one, so the sum of them is zero exactly when all are finite (the
    /// layer's `non_finite` then says which is not).
    ///
    /// Four sums, over every fourth value: independent chains the compiler turns
    /// into packed operations (one sum would be a serial chain: float addition is
    /// not reassociated), over all the runs, added up once at the end (a NaN in any
    /// lane makes the total NaN).
    pub(crate) fn all_finite(&self, written: &StepWritten) -> bool {
        let mut zero = [0.0; 4];
        for run in &written.real_runs {
            let chunks = self.reals[run.clone()].chunks_exact(4);
            let rest = chunks.remainder();
            for c in chunks {
                for (z, x) in zero.iter_mut().zip(c) {
                    *z += x * 0.0;
                }
            }
            for (z, x) in zero.iter_mut().zip(rest) {
                *z += x * 0.0;
            }
        }
        (zero[0] + zero[1]) + (zero[2] + zero[3]) == 0.0
    }
}

/// Copies the values of `runs` into `out` (resized to their count) with `pick`:
/// per run, two slices of one length, so one counter and no per-value checks.
fn save_runs<T: Copy + Default>(
    values: &[Value],
    (runs, n): (&[std::ops::Range<usize>], usize),
    out: &mut Vec<T>,
    pick: impl Fn(&Value, &mut T),
) {
    if out.len() != n {
        // the first step only: a backup sized by `StepBackup::new` already fits
        out.resize(n, T::default());
    }
    let mut k = 0;
    for run in runs {
        let saved = &mut out[k..k + run.len()];
        for (o, v) in saved.iter_mut().zip(&values[run.clone()]) {
            pick(v, o);
        }
        k += run.len();
    }
}

/// Puts back what [`save_runs`] saved from the same `runs`.
fn restore_runs<T: Copy>(
    values: &mut [Value],
    runs: &[std::ops::Range<usize>],
    saved: &[T],
    put: impl Fn(&mut Value, T),
) {
    let mut saved = saved.iter();
    for run in runs {
        for (v, x) in values[run.clone()].iter_mut().zip(saved.by_ref()) {
            put(v, *x);
        }
    }
}

/// `vrs` (ascending) as maximal runs of consecutive indices.
fn runs_of(vrs: impl Iterator<Item = u32>) -> Vec<std::ops::Range<usize>> {
    let mut runs: Vec<std::ops::Range<usize>> = vec![];
    for vr in vrs.map(|vr| vr as usize) {
        match runs.last_mut() {
            Some(run) if run.end == vr => run.end += 1,
            _ => runs.push(vr..vr + 1),
        }
    }
    runs
}

/// The value references a step can change ([`step_written`]), split by type:
/// the per-step backup and scan take the Reals and Booleans as runs of
/// consecutive value references (a model declares its outputs together), as plain
/// numbers and flags.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StepWritten {
    /// the Reals among them: ascending, maximal runs of consecutive indices
    pub real_runs: Vec<std::ops::Range<usize>>,
    /// the Booleans, the same way
    pub bool_runs: Vec<std::ops::Range<usize>>,
    /// how many Reals and Booleans the runs hold
    pub real_count: usize,
    /// (see `real_count`)
    pub bool_count: usize,
    /// the others: the Integers, then the Strings, each ascending
    pub others: Vec<u32>,
}

impl StepWritten {
    /// [`step_written`] of `info`, split.
    pub fn of(info: &ModelInfo) -> Self {
        let written = step_written(info);
        let of_type = |ty: VarType| {
            let written = &written;
            written
                .iter()
                .copied()
                .filter(move |vr| info.variables[*vr as usize].ty == ty)
        };
        let (real_runs, bool_runs) = (
            runs_of(of_type(VarType::Real)),
            runs_of(of_type(VarType::Boolean)),
        );
        let count = |runs: &[std::ops::Range<usize>]| runs.iter().map(|r| r.len()).sum();
        Self {
            real_count: count(&real_runs),
            bool_count: count(&bool_runs),
            real_runs,
            bool_runs,
            others: of_type(VarType::Integer)
                .chain(of_type(VarType::String))
                .collect(),
        }
    }

    /// All of them, ascending (for naming a non-finite one).
    pub fn all(&self) -> impl Iterator<Item = u32> + '_ {
        let mut all: Vec<u32> = self
            .real_runs
            .iter()
            .chain(&self.bool_runs)
            .flat_map(|run| run.clone().map(|vr| vr as u32))
            .chain(self.others.iter().copied())
            .collect();
        all.sort_unstable();
        all.into_iter()
    }
}

/// What [`Values::save_into`] keeps of a [`StepWritten`] before a step.
#[derive(Debug, Clone, Default)]
pub(crate) struct StepBackup {
    reals: Vec<f64>,
    bools: Vec<bool>,
    others: Vec<Value>,
}

impl StepBackup {
    /// A backup of `written`'s size, so no step resizes it.
    pub(crate) fn new(written: &StepWritten) -> Self {
        Self {
            reals: vec![0.0; written.real_count],
            bools: vec![false; written.bool_count],
            others: vec![],
        }
    }
}

/// `dst.clone_from(src)` with the case of every step, a Real onto a Real, first.
#[inline]
fn copy_value(dst: &mut Value, src: &Value) {
    match (dst, src) {
        (Value::Real(a), Value::Real(b)) => *a = *b,
        (dst, src) => dst.clone_from(src),
    }
}

/// What `fmi2SetReal` & co. need to accept a value when stepping without
/// [`check_set`]'s search: the declared type of a variable [`settable_when_stepping`]
/// and its bounds, clamped to the finite numbers (`-f64::MAX`/`f64::MAX` where none
/// is declared), so the two comparisons also refuse infinities and NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSettable {
    /// the declared type
    pub ty: VarType,
    min: f64,
    max: f64,
}

impl StepSettable {
    /// Finite and within the bounds: then [`check_bounds`] accepts `x` too. Where
    /// this says no, the caller asks [`check_bounds`], which decides and says why.
    #[inline]
    pub fn in_bounds(&self, x: f64) -> bool {
        // finite bounds: NaN fails both comparisons, an infinity one of them
        x >= self.min && x <= self.max
    }
}

/// The per-step check of `fmi2SetReal` for one value reference: the bounds of a Real
/// [`settable_when_stepping`] (as [`StepSettable`]), or an empty interval where the
/// variable is not such a Real, so one pair of comparisons accepts a value or sends
/// the call to the full checks (which then say why not).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealBounds {
    min: f64,
    max: f64,
}

impl RealBounds {
    /// Exactly what [`StepSettable::in_bounds`] accepts for a settable Real; nothing
    /// for any other variable.
    #[inline]
    pub fn accepts(&self, x: f64) -> bool {
        x >= self.min && x <= self.max
    }
}

/// [`RealBounds`] per value reference, from [`step_settable`].
pub fn step_real_bounds(settable: &[Option<StepSettable>]) -> Vec<RealBounds> {
    let none = RealBounds {
        min: f64::INFINITY,
        max: f64::NEG_INFINITY,
    };
    settable
        .iter()
        .map(|s| match s {
            Some(s) if s.ty == VarType::Real => RealBounds {
                min: s.min,
                max: s.max,
            },
            _ => none,
        })
        .collect()
}

/// Per value reference: [`StepSettable`] where [`settable_when_stepping`] says yes.
pub fn step_settable(info: &ModelInfo) -> Vec<Option<StepSettable>> {
    info.variables
        .iter()
        .zip(settable_when_stepping(info))
        .map(|(d, ok)| {
            ok.then(|| StepSettable {
                ty: d.ty,
                min: d.min.unwrap_or(f64::NEG_INFINITY).max(-f64::MAX),
                max: d.max.unwrap_or(f64::INFINITY).min(f64::MAX),
            })
        })
        .collect()
}

/// The value references a step can change: all but inputs and parameters, which
/// only the master sets (FMI 2.0 section 4.2.4), each checked finite and in bounds
/// when set, and derivatives, which are computed when read. The layer backs up and
/// scans just these around `fmi2DoStep`.
pub fn step_written(info: &ModelInfo) -> Vec<u32> {
    (0..)
        .zip(&info.variables)
        .filter(|(_, d)| {
            !matches!(d.causality, Causality::Input | Causality::Parameter)
                && d.derivative.is_none()
        })
        .map(|(vr, _)| vr)
        .collect()
}

/// Checks that the variable at `vr` exists, has type `ty` and may be set in `phase`
/// (FMI 2.0 section 4.2.4: before initialization, any variable with a start value
/// that is not constant; in initialization mode the same; when stepping, only
/// inputs and tunable parameters).
#[inline]
pub fn check_set(info: &ModelInfo, vr: u32, ty: VarType, phase: Phase) -> Result<&VarDecl, String> {
    let decl = lookup(info, vr, ty)?;
    if decl.variability == Variability::Constant {
        return Err(format!("{} is a constant and cannot be set", decl.name));
    }
    let settable_before = match decl.causality {
        Causality::Input => true,
        Causality::Parameter => true,
        _ => matches!(
            decl.effective_initial(),
            Some(Initial::Exact | Initial::Approx)
        ),
    };
    let ok = match phase {
        Phase::Instantiated | Phase::InitializationMode => settable_before,
        Phase::StepComplete | Phase::EventMode => {
            decl.causality == Causality::Input
                || (decl.causality == Causality::Parameter
                    && decl.variability == Variability::Tunable)
        }
        // FMI 2.0 §3.2.3: continuous-time inputs only
        Phase::ContinuousTimeMode => {
            decl.causality == Causality::Input && decl.variability == Variability::Continuous
        }
        _ => false,
    };
    let running = matches!(
        phase,
        Phase::StepComplete | Phase::EventMode | Phase::ContinuousTimeMode
    );
    if ok {
        Ok(decl)
    } else if running && decl.causality == Causality::Parameter {
        Err(format!(
            "{} is a fixed parameter: it can only be set before fmi2ExitInitializationMode",
            decl.name
        ))
    } else {
        Err(format!(
            "{} ({}) cannot be set in state {}",
            decl.name,
            decl.causality,
            phase.name()
        ))
    }
}

/// The declaration at `vr`, which must have type `ty`.
#[inline]
pub fn lookup(info: &ModelInfo, vr: u32, ty: VarType) -> Result<&VarDecl, String> {
    let decl = info.variables.get(vr as usize).ok_or_else(|| {
        format!(
            "unknown value reference {vr} (this FMU has 0..{})",
            info.variables.len()
        )
    })?;
    if decl.ty != ty {
        return Err(format!(
            "value reference {vr} is {} of type {}, not {}",
            decl.name, decl.ty, ty
        ));
    }
    Ok(decl)
}

/// Checks a Real or Integer against the declared bounds; Reals must be finite.
#[inline]
pub fn check_bounds(decl: &VarDecl, x: f64) -> Result<(), String> {
    if x.is_finite() && !decl.min.is_some_and(|m| x < m) && !decl.max.is_some_and(|m| x > m) {
        Ok(())
    } else {
        bounds_error(decl, x)
    }
}

/// Why [`check_bounds`] refuses `x` (out of line: the per-call path stays small).
#[cold]
fn bounds_error(decl: &VarDecl, x: f64) -> Result<(), String> {
    if !x.is_finite() {
        return Err(format!("{} = {x} is not a finite number", decl.name));
    }
    // a huge or tiny number in exponent form: 1e200, not 201 digits; the bounds too
    // (a strict `> 0` is declared as the smallest normal double, docs/model.md §2),
    // where a declared 1e-6 still reads 0.000001
    let show = |v: f64, tiny: f64| {
        if v != 0.0 && !(tiny..1e15).contains(&v.abs()) {
            format!("{v:e}")
        } else {
            v.to_string()
        }
    };
    let bound = |v: f64| show(v, 1e-6);
    Err(format!(
        "{} = {} lies outside its declared range [{}, {}]",
        decl.name,
        show(x, 1e-5),
        decl.min.map_or("-inf".into(), bound),
        decl.max.map_or("inf".into(), bound),
    ))
}

/// Per value reference: whether [`check_set`] accepts it when stepping (with its
/// declared type), so `fmi2SetReal` & co. skip the search on their per-step path.
pub fn settable_when_stepping(info: &ModelInfo) -> Vec<bool> {
    (0..)
        .zip(&info.variables)
        .map(|(vr, d)| check_set(info, vr, d.ty, Phase::StepComplete).is_ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::declare::Var;

    fn info() -> ModelInfo {
        ModelInfo::new(
            "T",
            "test",
            vec![
                VarDecl::input_real("u", "N.m", 0.0, ""),
                VarDecl::parameter_real("k", "", 2.0, ""),
                VarDecl::parameter_real("g", "", 1.0, "").tunable(),
                VarDecl::output_real("y", "N.m", ""),
                VarDecl::parameter_integer("n", 3, "")
                    .with_min(1.0)
                    .with_max(5.0),
            ],
        )
    }

    #[test]
    fn starts_fill_the_store() {
        let v = Values::from_starts(&info());
        assert_eq!(v.real(Var::declared_at(1)), 2.0);
        assert_eq!(v.integer(Var::declared_at(4)), 3);
        assert!(v.matches(&info()));
    }

    #[test]
    fn fixed_parameter_rejected_after_initialization() {
        let i = info();
        assert!(check_set(&i, 1, VarType::Real, Phase::Instantiated).is_ok());
        let e = check_set(&i, 1, VarType::Real, Phase::StepComplete).unwrap_err();
        assert!(e.contains("fixed parameter"), "{e}");
        assert!(check_set(&i, 2, VarType::Real, Phase::StepComplete).is_ok());
        assert!(check_set(&i, 0, VarType::Real, Phase::StepComplete).is_ok());
    }

    #[test]
    fn outputs_unknown_refs_and_wrong_types_rejected() {
        let i = info();
        assert!(check_set(&i, 3, VarType::Real, Phase::Instantiated).is_err());
        assert!(check_set(&i, 99, VarType::Real, Phase::Instantiated)
            .unwrap_err()
            .contains("unknown"));
        assert!(check_set(&i, 4, VarType::Real, Phase::Instantiated)
            .unwrap_err()
            .contains("Integer"));
    }

    #[test]
    fn per_vr_tables_follow_the_declaration() {
        let i = info();
        // u (input) and g (tunable) may be set when stepping; k, y, n may not
        assert_eq!(
            settable_when_stepping(&i),
            [true, false, true, false, false]
        );
        // a step writes only y: inputs and parameters are the master's
        assert_eq!(step_written(&i), [3]);
        let written = StepWritten::of(&i);
        assert_eq!(
            (written.real_runs.clone(), written.others.len()),
            (vec![std::ops::Range { start: 3, end: 4 }], 0)
        );
        let mut v = Values::from_starts(&i);
        let mut saved = StepBackup::default();
        v.set_real(Var::declared_at(3), 7.0);
        v.save_into(&written, &mut saved);
        v.set_real(Var::declared_at(3), f64::NAN);
        assert!(!v.all_finite(&written));
        v.restore_from(&written, &saved);
        assert_eq!(v.real(Var::declared_at(3)), 7.0);
        assert!(v.all_finite(&written));
    }

    #[test]
    fn the_backup_of_a_step_restores_reals_and_the_other_types() {
        let i = ModelInfo::new(
            "T",
            "test",
            vec![
                VarDecl::input_real("u", "", 0.0, ""),
                VarDecl::output_boolean("b", ""),
                VarDecl::output_real("y", "", ""),
                VarDecl::output_integer("n", ""),
            ],
        );
        let written = StepWritten::of(&i);
        assert_eq!(
            (
                written.real_runs.clone(),
                written.bool_runs.clone(),
                written.others.clone()
            ),
            (
                vec![std::ops::Range { start: 2, end: 3 }],
                vec![std::ops::Range { start: 1, end: 2 }],
                vec![3]
            )
        );
        assert_eq!(written.all().collect::<Vec<_>>(), [1, 2, 3]);
        let runs = StepWritten::of(&ModelInfo::new(
            "T",
            "test",
            vec![
                VarDecl::input_real("u", "", 0.0, ""),
                VarDecl::output_real("y1", "", ""),
                VarDecl::output_real("y2", "", ""),
                VarDecl::output_boolean("b", ""),
                VarDecl::output_real("y3", "", ""),
            ],
        ));
        assert_eq!(
            (runs.real_runs, runs.bool_runs),
            (vec![1..3, 4..5], vec![std::ops::Range { start: 3, end: 4 }])
        );
        let mut v = Values::from_starts(&i);
        let mut saved = StepBackup::default();
        for round in 0..2 {
            v.set_boolean(Var::declared_at(1), true);
            v.set_real(Var::declared_at(2), 7.0 + f64::from(round));
            v.set_integer(Var::declared_at(3), 5);
            v.save_into(&written, &mut saved);
            v.set_boolean(Var::declared_at(1), false);
            v.set_real(Var::declared_at(2), f64::NAN);
            v.set_integer(Var::declared_at(3), -1);
            v.restore_from(&written, &saved);
            assert_eq!(
                (
                    v.boolean(Var::declared_at(1)),
                    v.real(Var::declared_at(2)),
                    v.integer(Var::declared_at(3))
                ),
                (true, 7.0 + f64::from(round), 5)
            );
        }
    }

    /// An FMU state holds the values as the list of [`Value`]s, whatever the
    /// layout in memory; a round trip gives the same values back.
    #[test]
    fn values_serialize_as_the_list_of_values() {
        let i = info();
        let mut v = Values::from_starts(&i);
        v.set_real(Var::declared_at(0), -2.5);
        v.set_real(Var::declared_at(3), 7.0);
        let list: Vec<Value> = v.iter().collect();
        assert_eq!(
            list,
            [
                Value::Real(-2.5),
                Value::Real(2.0),
                Value::Real(1.0),
                Value::Real(7.0),
                Value::Integer(3)
            ]
        );
        let bytes = postcard::to_stdvec(&v).unwrap();
        assert_eq!(bytes, postcard::to_stdvec(&list).unwrap());
        let back: Values = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(back, v);
        assert_eq!(
            (
                back.real(Var::declared_at(3)),
                back.integer(Var::declared_at(4))
            ),
            (7.0, 3)
        );
        // a raw value reference of another type reads as NaN and is not written
        let mut back = back;
        back.set_real(Var::declared_at(4), 1.0);
        assert!(back.real(Var::declared_at(4)).is_nan() && back.integer(Var::declared_at(4)) == 3);
    }

    #[test]
    fn step_settable_agrees_with_check_set_and_check_bounds() {
        let i = info();
        let table = step_settable(&i);
        let reals = step_real_bounds(&table);
        assert_eq!(reals.len(), i.variables.len());
        for (vr, d) in (0..).zip(&i.variables) {
            let slow_ok = |x: f64| {
                check_set(&i, vr, d.ty, Phase::StepComplete).is_ok() && check_bounds(d, x).is_ok()
            };
            let real_ok = |x: f64| {
                check_set(&i, vr, VarType::Real, Phase::StepComplete).is_ok()
                    && check_bounds(d, x).is_ok()
            };
            for x in [
                -1.0,
                0.0,
                1.0,
                3.0,
                5.0,
                6.0,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::MAX,
                -f64::MAX,
            ] {
                // fmi2SetReal's verdict: exactly the full checks' for a Real
                assert_eq!(reals[vr as usize].accepts(x), real_ok(x), "vr {vr}, x {x}");
                if let Some(s) = table[vr as usize] {
                    assert_eq!(s.ty, d.ty);
                    // the fast verdict never accepts what the slow path refuses
                    assert!(!s.in_bounds(x) || slow_ok(x), "vr {vr}, x {x}");
                    assert_eq!(s.in_bounds(x), slow_ok(x), "vr {vr}, x {x}");
                } else {
                    assert!(check_set(&i, vr, d.ty, Phase::StepComplete).is_err());
                }
            }
        }
        let scan = |reals: &[u32]| StepWritten {
            real_runs: reals
                .iter()
                .map(|vr| *vr as usize..*vr as usize + 1)
                .collect(),
            bool_runs: vec![],
            real_count: reals.len(),
            bool_count: 0,
            others: vec![],
        };
        let mut v = Values::from_starts(&i);
        assert!(v.all_finite(&scan(&[0, 1, 3])));
        v.set_real(Var::declared_at(3), f64::INFINITY);
        assert!(!v.all_finite(&scan(&[0, 3])) && v.all_finite(&scan(&[0, 1])));
    }

    #[test]
    fn the_scan_finds_a_non_finite_real_at_every_position_of_a_run() {
        let n = 11;
        let all = StepWritten {
            real_runs: vec![std::ops::Range { start: 1, end: n }],
            bool_runs: vec![],
            real_count: n - 1,
            bool_count: 0,
            others: vec![],
        };
        let finite = Values {
            reals: (0..n)
                .map(|k| f64::MAX * if k % 2 == 0 { 1.0 } else { -0.5 })
                .collect(),
            rest: vec![Value::Real(f64::NAN); n],
        };
        assert!(finite.all_finite(&all));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..n {
                let mut v = finite.clone();
                v.reals[k] = bad;
                // position 0 lies outside the run
                assert_eq!(v.all_finite(&all), k == 0, "{bad} at {k}");
            }
        }
    }

    #[test]
    fn bounds_and_non_finite() {
        let i = info();
        let n = &i.variables[4];
        assert!(check_bounds(n, 6.0).is_err());
        assert!(check_bounds(n, 5.0).is_ok());
        assert!(check_bounds(&i.variables[0], f64::NAN).is_err());
        assert!(check_bounds(&i.variables[0], f64::INFINITY).is_err());
    }

    #[test]
    fn a_refusal_shows_tiny_and_huge_bounds_in_exponent_form() {
        let mut d = info().variables[0];
        d.min = Some(crate::declare::POSITIVE);
        d.max = Some(1e200);
        let e = check_bounds(&d, -5.0).unwrap_err();
        assert!(
            e.ends_with("= -5 lies outside its declared range [2.2250738585072014e-308, 1e200]"),
            "{e}"
        );
    }
}
