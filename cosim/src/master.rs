//! The fixed-step masters and the recorder.
//!
//! Communication point `k` is `t_k = k h`, `k = 0..=N`, `N h` = the stop time.
//! Initialization runs in reverse step order: each slave gets
//! `fmi2SetupExperiment` (+ the stop time if it is [`Timing::Continuous`]) and
//! `fmi2EnterInitializationMode`, its start values, its inputs from the slaves
//! initialized before it, `fmi2ExitInitializationMode`; then its outputs are read.
//!
//! - [`Algorithm::GaussSeidel`]: per step, each slave in step order gets its inputs
//!   from the latest outputs (of this step for the slaves before it), steps, and
//!   its outputs are read at once.
//! - [`Algorithm::Jacobi`]: per step, every slave gets its inputs from the outputs
//!   of the previous exchange, all step, then all outputs are read.
//!
//! Row `k` of the recording holds `t_k`, each slave's connected inputs as set
//! before `doStep(t_k)` and its outputs: a [`Timing::Continuous`] slave's at `t_k`
//! (read before its step), a [`Timing::Sampled`] slave's of `doStep(t_k)`. At
//! `k = N` only sampled slaves step. Booleans and Integers are recorded as numbers.
//!
//! Nothing allocates per step: value references, exchange buffers and the whole
//! recording are sized before the first step.

use crate::graph::{System, Timing};
use crate::slave::{Causality, Kind, Slave};
use crate::{Error, Result};

/// How the slaves exchange values within one communication step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// In step order, each slave sees the outputs its predecessors produced in this step.
    GaussSeidel,
    /// All slaves see the outputs of the previous step.
    Jacobi,
}

/// What a master does when a slave's `fmi2DoStep` answers fmi2Discard, "the step
/// could not be completed" (FMI 2.0 section 4.2.3; docs/cosimulation.md §0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnDiscard {
    /// Stop the run with the slave's [`Error::Discarded`] (the FMU's message). What
    /// costs nothing per step, and leaves the results of a run to its one step size.
    #[default]
    Stop,
    /// Before each step of a slave that can (`canGetAndSetFMUstate` and
    /// `canHandleVariableCommunicationStepSize`) keep its state; when that step is
    /// discarded, restore it and redo the step as 2, then 4, ... up to
    /// 2<sup>halvings</sup> (at most 2<sup>30</sup>) equal sub-steps, with the inputs held as
    /// over the whole step. Stops as [`OnDiscard::Stop`] when the slave cannot, or
    /// when the finest sub-steps are discarded too; the error says which.
    Retry {
        /// how many times the step is halved at most
        halvings: u32,
    },
}

/// `fmi2DoStep(t, h)` of `s` under `policy`; counts a step redone in sub-steps in
/// `retried`. Allocates nothing unless a step is discarded.
fn do_step(
    s: &mut dyn Slave,
    policy: OnDiscard,
    t: f64,
    h: f64,
    retried: &mut usize,
) -> Result<()> {
    let OnDiscard::Retry { halvings } = policy else {
        return s.do_step(t, h);
    };
    let can = s.can_keep_state() && s.can_vary_step();
    if can {
        s.keep_state()?;
    }
    let mut last = match s.do_step(t, h) {
        Err(e @ Error::Discarded { .. }) => e,
        r => return r,
    };
    if !can {
        return Err(noted(
            last,
            "not retried: the slave cannot restore its state and vary its step (canGetAndSetFMUstate, canHandleVariableCommunicationStepSize)",
        ));
    }
    let halvings = halvings.min(30);
    for level in 1..=halvings {
        s.restore_kept(t)?;
        match sub_steps(s, t, h, 1 << level) {
            Ok(()) => {
                *retried += 1;
                return Ok(());
            }
            Err(e @ Error::Discarded { .. }) => last = e,
            Err(e) => return Err(e),
        }
    }
    Err(noted(
        last,
        &format!(
            "the step from t = {t} was discarded also in {} sub-steps",
            1u64 << halvings
        ),
    ))
}

/// `[t, t + h]` in `n` equal sub-steps, the last ending at `t + h` exactly.
fn sub_steps(s: &mut dyn Slave, t: f64, h: f64, n: u64) -> Result<()> {
    let at = |j: u64| {
        if j == n {
            t + h
        } else {
            t + h * j as f64 / n as f64
        }
    };
    for j in 0..n {
        let (a, b) = (at(j), at(j + 1));
        s.do_step(a, b - a)?;
    }
    Ok(())
}

/// `e` with `note` added to what the FMU said.
fn noted(e: Error, note: &str) -> Error {
    match e {
        Error::Discarded {
            instance,
            call,
            why,
        } => Error::Discarded {
            instance,
            call,
            why: Some(why.map_or(note.to_owned(), |w| format!("{w}; {note}"))),
        },
        e => e,
    }
}

/// The number of communication steps of `step` that make up `stop`.
pub fn step_count(stop: f64, step: f64) -> Result<usize> {
    if !(step > 0.0 && step.is_finite() && stop > 0.0 && stop.is_finite()) {
        return Err(Error::Experiment(format!(
            "stop time {stop} and step {step} must be positive"
        )));
    }
    let n = (stop / step).round();
    if (n * step - stop).abs() > 1e-9 * step {
        return Err(Error::Experiment(format!(
            "stop time {stop} is not a whole number of steps of {step}"
        )));
    }
    Ok(n as usize)
}

/// Inputs of one type of one slave: value references, the values set, and where
/// each comes from (an index into [`Master`]'s exchanged values).
#[derive(Default)]
struct Inputs<T> {
    vrs: Vec<u32>,
    vals: Vec<T>,
    src: Vec<usize>,
}

/// One slave's exchange buffers.
struct Port {
    reals: Inputs<f64>,
    integers: Inputs<i32>,
    booleans: Inputs<bool>,
    /// connected inputs, in connection order: index into the three lists above
    inputs: Vec<(Kind, usize)>,
    /// every output, read after each step into `values[at..]`: Reals, Booleans, Integers
    real_vrs: Vec<u32>,
    bool_vrs: Vec<u32>,
    int_vrs: Vec<u32>,
    bools: Vec<bool>,
    ints: Vec<i32>,
    at: usize,
    /// the first column of this slave in the full row
    col: usize,
    /// [`Port::reals_only`], once the connections are known
    reals_only_inputs: bool,
}

impl Port {
    fn outputs(&self) -> usize {
        self.real_vrs.len() + self.bool_vrs.len() + self.int_vrs.len()
    }

    fn width(&self) -> usize {
        self.inputs.len() + self.outputs()
    }

    fn read(&mut self, slave: &mut dyn Slave, values: &mut [f64]) -> Result<()> {
        let (nr, nb) = (self.real_vrs.len(), self.bool_vrs.len());
        let out = &mut values[self.at..self.at + self.outputs()];
        if nr > 0 {
            slave.get_reals_into(&self.real_vrs, &mut out[..nr])?;
        }
        if nb > 0 {
            slave.get_booleans_into(&self.bool_vrs, &mut self.bools)?;
            for (o, b) in out[nr..nr + nb].iter_mut().zip(&self.bools) {
                *o = f64::from(u8::from(*b));
            }
        }
        if !self.int_vrs.is_empty() {
            slave.get_integers_into(&self.int_vrs, &mut self.ints)?;
            for (o, i) in out[nr + nb..].iter_mut().zip(&self.ints) {
                *o = f64::from(*i);
            }
        }
        Ok(())
    }

    fn write(&mut self, slave: &mut dyn Slave, values: &[f64]) -> Result<()> {
        let r = &mut self.reals;
        for (v, &s) in r.vals.iter_mut().zip(&r.src) {
            *v = values[s];
        }
        if !r.vrs.is_empty() {
            slave.set_reals(&r.vrs, &r.vals)?;
        }
        let i = &mut self.integers;
        for (v, &s) in i.vals.iter_mut().zip(&i.src) {
            // exact: the value came from an fmi2Integer
            *v = values[s] as i32;
        }
        if !i.vrs.is_empty() {
            slave.set_integers(&i.vrs, &i.vals)?;
        }
        let b = &mut self.booleans;
        for (v, &s) in b.vals.iter_mut().zip(&b.src) {
            *v = values[s] != 0.0;
        }
        if !b.vrs.is_empty() {
            slave.set_booleans(&b.vrs, &b.vals)?;
        }
        Ok(())
    }

    /// [`Self::write`] within a step that records into `row`: inputs that are the
    /// Reals alone ([`Self::reals_only`]) are gathered straight into their columns
    /// of `row` and set from there (no copy in between); [`Self::record_step`] then
    /// adds the rest of the port's columns. (`reals.vals` then keeps the inputs of
    /// the last [`Self::write`], i.e. of initialization.)
    fn write_step(&mut self, slave: &mut dyn Slave, values: &[f64], row: &mut [f64]) -> Result<()> {
        if !self.reals_only_inputs {
            return self.write(slave, values);
        }
        let r = &self.reals;
        let ins = &mut row[self.col..self.col + r.src.len()];
        for (v, &s) in ins.iter_mut().zip(&r.src) {
            *v = values[s];
        }
        if !r.vrs.is_empty() {
            slave.set_reals(&r.vrs, ins)?;
        }
        Ok(())
    }

    /// [`Self::record`] after [`Self::write_step`]: the inputs it put into `row`
    /// already are in place.
    fn record_step(&self, values: &[f64], row: &mut [f64]) {
        if !self.reals_only_inputs {
            return self.record(values, row);
        }
        let outs = &mut row[self.col + self.inputs.len()..self.col + self.width()];
        outs.copy_from_slice(&values[self.at..self.at + self.outputs()]);
    }

    /// Whether the connected inputs are the Reals alone, in connection order, so
    /// [`Self::record`] copies them as one slice.
    fn reals_only(&self) -> bool {
        self.inputs.len() == self.reals.vals.len()
            && self
                .inputs
                .iter()
                .enumerate()
                .all(|(k, &(kind, i))| kind == Kind::Real && i == k)
    }

    /// Copies the inputs set and the outputs into this slave's part of `row`.
    fn record(&self, values: &[f64], row: &mut [f64]) {
        let row = &mut row[self.col..self.col + self.width()];
        let (ins, outs) = row.split_at_mut(self.inputs.len());
        outs.copy_from_slice(&values[self.at..self.at + self.outputs()]);
        if self.reals_only_inputs {
            ins.copy_from_slice(&self.reals.vals);
            return;
        }
        for (x, &(kind, i)) in ins.iter_mut().zip(&self.inputs) {
            *x = match kind {
                Kind::Real => self.reals.vals[i],
                Kind::Integer => f64::from(self.integers.vals[i]),
                Kind::Boolean => f64::from(u8::from(self.booleans.vals[i])),
                Kind::String => f64::NAN,
            };
        }
    }
}

/// The recording: selected columns of every row, in one preallocated block.
#[derive(Debug, Clone)]
pub struct Recorder {
    columns: Vec<String>,
    /// for each recorded column, its index in the master's full row
    picks: Vec<usize>,
    /// the block, zeros past `filled`: a whole row is written in place
    /// ([`Recorder::next_row`]), not assembled elsewhere and copied
    data: Vec<f64>,
    /// how many values of `data` are recorded rows
    filled: usize,
    /// `None`: every column
    selection: Option<Vec<String>>,
    /// `picks` is `0..` the full row's width: a row is copied whole
    whole_rows: bool,
    /// [`Recorder::none`]: nothing is recorded
    off: bool,
    /// [`Recorder::limit`]: the most bytes the block may take
    max_bytes: Option<usize>,
}

impl Recorder {
    /// Records every column: `time`, then per slave in step order its connected
    /// inputs (`<instance>.<input>`, in connection order) and its outputs (Reals,
    /// then Booleans, then Integers, each in modelDescription order).
    pub fn all() -> Self {
        Self {
            columns: vec![],
            picks: vec![],
            data: vec![],
            filled: 0,
            selection: None,
            whole_rows: false,
            off: false,
            max_bytes: None,
        }
    }

    /// Records nothing (no columns, no rows): for timing a run, in memory that does
    /// not grow with its length.
    pub fn none() -> Self {
        Self {
            off: true,
            ..Self::all()
        }
    }

    /// The same recorder, refusing (in [`Master::new`], before the first step) a
    /// recording whose block of `rows x columns` f64 would take more than
    /// `max_bytes`, with an error that says how much it would need.
    pub fn limit(self, max_bytes: usize) -> Self {
        Self {
            max_bytes: Some(max_bytes),
            ..self
        }
    }

    /// The bytes of the block for `rows` rows of `columns` values (saturating).
    pub fn bytes_for(rows: usize, columns: usize) -> usize {
        rows.saturating_mul(columns)
            .saturating_mul(std::mem::size_of::<f64>())
    }

    /// Records `time` and the named columns (`<instance>.<variable>`), in this order.
    pub fn select<S: AsRef<str>>(names: &[S]) -> Self {
        Self {
            selection: Some(names.iter().map(|s| s.as_ref().to_owned()).collect()),
            ..Self::all()
        }
    }

    fn bind(&mut self, full: &[String], rows: usize) -> Result<()> {
        if self.off {
            self.columns.clear();
            self.picks.clear();
            self.whole_rows = false;
            return Ok(());
        }
        let picks: Vec<usize> = match &self.selection {
            None => (0..full.len()).collect(),
            Some(names) => std::iter::once(Ok(0))
                .chain(names.iter().map(|n| {
                    full.iter().position(|c| c == n).ok_or_else(|| {
                        Error::Variable(format!(
                            "cannot record {n}: not an input or output of the system (columns are <instance>.<variable>)"
                        ))
                    })
                }))
                .collect::<Result<_>>()?,
        };
        self.columns = picks.iter().map(|&i| full[i].clone()).collect();
        self.whole_rows =
            picks.len() == full.len() && picks.iter().enumerate().all(|(k, &i)| k == i);
        self.picks = picks;
        // Prefault in set-up, the usual real-time practice: `with_capacity` only
        // reserves address space (a case-1 run's 20,001 x 57 f64 are 9 MB), and the
        // kernel would map each 4 kB page on its first write, inside the stepping loop
        // (about 2,200 page faults there). Writing the block once here moves that
        // cost into `Master::new`, i.e. into the load time (docs/benchmarks.md).
        // (`vec![0.0; n]` would not do: zeroed memory comes from the kernel unmapped)
        let bytes = Self::bytes_for(rows, self.columns.len());
        if let Some(max) = self.max_bytes.filter(|max| bytes > *max) {
            return Err(Error::Experiment(format!(
                "the recording of {rows} rows x {} columns would need {} of memory, more than the {} allowed",
                self.columns.len(),
                human_bytes(bytes),
                human_bytes(max)
            )));
        }
        // an allocation the system refuses is an error, not an abort
        let n = rows.saturating_mul(self.columns.len());
        self.data = Vec::new();
        self.data.try_reserve_exact(n).map_err(|_| {
            Error::Experiment(format!(
                "the recording of {rows} rows x {} columns would need {} of memory: the system refused it",
                self.columns.len(),
                human_bytes(bytes)
            ))
        })?;
        self.data.resize(n, 0.0);
        self.filled = 0;
        Ok(())
    }

    /// The slots of the next row (growing the block if all are used), when rows are
    /// recorded whole: the master writes the full row there; [`Self::commit_row`]
    /// then records it.
    fn next_row(&mut self) -> Option<&mut [f64]> {
        if !self.whole_rows {
            return None;
        }
        let end = self.filled + self.columns.len();
        if end > self.data.len() {
            self.data.resize(end, 0.0);
        }
        Some(&mut self.data[self.filled..end])
    }

    /// Records the row written into [`Self::next_row`].
    fn commit_row(&mut self) {
        self.filled += self.columns.len();
    }

    /// Records the picked columns of the full row `row` (not whole rows).
    fn push(&mut self, row: &[f64]) {
        if self.off {
            return;
        }
        self.data.truncate(self.filled);
        self.data.extend(self.picks.iter().map(|&i| row[i]));
        self.filled = self.data.len();
    }

    fn recorded(&self) -> &[f64] {
        &self.data[..self.filled]
    }

    /// The column names (the first is `time`).
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The rows recorded so far.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.recorded().chunks_exact(self.columns.len().max(1))
    }

    /// Row `k`.
    pub fn row(&self, k: usize) -> Option<&[f64]> {
        let w = self.columns.len();
        self.recorded().get(k * w..(k + 1) * w)
    }

    /// The number of rows recorded.
    pub fn len(&self) -> usize {
        self.filled / self.columns.len().max(1)
    }

    /// Whether nothing was recorded yet.
    pub fn is_empty(&self) -> bool {
        self.filled == 0
    }

    /// The column names and the rows, for a CSV writer.
    pub fn into_table(self) -> (Vec<String>, Vec<Vec<f64>>) {
        let w = self.columns.len().max(1);
        let rows = self
            .recorded()
            .chunks_exact(w)
            .map(<[f64]>::to_vec)
            .collect();
        (self.columns, rows)
    }
}

/// `bytes` for a message, to three digits in powers of 1000: `912 bytes`, `9.12 MB`,
/// `456 TB`.
pub fn human_bytes(bytes: usize) -> String {
    let units = ["kB", "MB", "GB", "TB", "PB", "EB"];
    let mut x = bytes as f64;
    let mut unit = "bytes";
    for u in units {
        if x < 999.5 {
            break;
        }
        x /= 1000.0;
        unit = u;
    }
    match x {
        _ if unit == "bytes" => format!("{bytes} bytes"),
        x if x >= 99.95 => format!("{x:.0} {unit}"),
        x if x >= 9.995 => format!("{x:.1} {unit}"),
        x => format!("{x:.2} {unit}"),
    }
}

/// A system, initialized and ready to step at a fixed communication step.
pub struct Master {
    system: System,
    ports: Vec<Port>,
    algorithm: Algorithm,
    step: f64,
    steps: usize,
    /// the next communication point
    k: usize,
    /// every slave's outputs, the values exchanged
    values: Vec<f64>,
    row: Vec<f64>,
    full: Vec<String>,
    recorder: Recorder,
    initialized: bool,
    on_discard: OnDiscard,
    /// steps redone in sub-steps after a discard ([`OnDiscard::Retry`])
    retried: usize,
}

fn inputs_of<T: Default + Clone>(list: &mut Inputs<T>, vr: u32, src: usize) -> usize {
    list.vrs.push(vr);
    list.vals.push(T::default());
    list.src.push(src);
    list.vrs.len() - 1
}

impl Master {
    /// A master for `system` over `[0, stop]` at step `step`, recording into
    /// `recorder`. Call [`Master::initialize`] before stepping.
    pub fn new(
        system: System,
        algorithm: Algorithm,
        step: f64,
        stop: f64,
        mut recorder: Recorder,
    ) -> Result<Self> {
        let steps = step_count(stop, step)?;
        let mut ports = Vec::with_capacity(system.members.len());
        let mut at = 0;
        let mut full = vec!["time".to_owned()];
        // outputs first: the inputs' sources are indices into `values`
        for m in &system.members {
            let outs = || {
                m.slave
                    .variables()
                    .iter()
                    .filter(|v| v.causality == Causality::Output)
            };
            let of = |k: Kind| outs().filter(move |v| v.kind == k);
            let port = Port {
                reals: Inputs::default(),
                integers: Inputs::default(),
                booleans: Inputs::default(),
                inputs: vec![],
                real_vrs: of(Kind::Real).map(|v| v.vr).collect(),
                bool_vrs: of(Kind::Boolean).map(|v| v.vr).collect(),
                int_vrs: of(Kind::Integer).map(|v| v.vr).collect(),
                bools: vec![false; of(Kind::Boolean).count()],
                ints: vec![0; of(Kind::Integer).count()],
                at,
                col: 0,
                reals_only_inputs: false,
            };
            at += port.outputs();
            ports.push(port);
        }
        for c in &system.connections {
            let from = &ports[c.from.0];
            let k = [&from.real_vrs, &from.bool_vrs, &from.int_vrs]
                .iter()
                .scan(0, |base, vrs| {
                    let found = vrs
                        .iter()
                        .position(|v| *v == c.output.vr)
                        .map(|i| *base + i);
                    *base += vrs.len();
                    Some(found)
                })
                .flatten()
                .next()
                .ok_or_else(|| Error::Graph(format!("{} is not an output", c.output.name)))?;
            let src = from.at + k;
            let to = &mut ports[c.to.0];
            let i = match c.input.kind {
                Kind::Real => inputs_of(&mut to.reals, c.input.vr, src),
                Kind::Integer => inputs_of(&mut to.integers, c.input.vr, src),
                Kind::Boolean => inputs_of(&mut to.booleans, c.input.vr, src),
                Kind::String => {
                    return Err(Error::Graph("String connections are not supported".into()))
                }
            };
            to.inputs.push((c.input.kind, i));
        }
        for (i, (p, m)) in ports.iter_mut().zip(&system.members).enumerate() {
            let name = &m.name;
            p.col = full.len();
            p.reals_only_inputs = p.reals_only();
            let col = |v: &str| format!("{name}.{v}");
            for c in system.connections.iter().filter(|c| c.to.0 == i) {
                full.push(col(&c.input.name));
            }
            let vars = m.slave.variables();
            for vrs in [&p.real_vrs, &p.bool_vrs, &p.int_vrs] {
                for vr in vrs {
                    let v = vars
                        .iter()
                        .find(|v| v.vr == *vr && v.causality == Causality::Output);
                    full.push(col(v.map_or("?", |v| v.name.as_str())));
                }
            }
        }
        recorder.bind(&full, steps + 1)?;
        Ok(Self {
            row: vec![f64::NAN; full.len()],
            values: vec![0.0; at],
            full,
            system,
            ports,
            algorithm,
            step,
            steps,
            k: 0,
            recorder,
            initialized: false,
            on_discard: OnDiscard::default(),
            retried: 0,
        })
    }

    /// The same master, answering a discarded step with `policy` (default:
    /// [`OnDiscard::Stop`]).
    pub fn on_discard(mut self, policy: OnDiscard) -> Self {
        self.on_discard = policy;
        self
    }

    /// How many slave steps were discarded and redone in sub-steps so far
    /// ([`OnDiscard::Retry`]).
    pub fn retried_steps(&self) -> usize {
        self.retried
    }

    /// Initialization in reverse step order (module docs): so a slave's
    /// initial-input check sees the initial outputs of the slaves after it.
    pub fn initialize(&mut self) -> Result<()> {
        if self.initialized {
            return Err(Error::Experiment(
                "the system is already initialized".into(),
            ));
        }
        let stop = self.steps as f64 * self.step;
        for i in (0..self.ports.len()).rev() {
            let m = &mut self.system.members[i];
            let s = m.slave.as_mut();
            s.setup(0.0, (m.timing == Timing::Continuous).then_some(stop))?;
            for (name, value) in &m.starts {
                s.set(name, value).map_err(|e| match e {
                    Error::Variable(why) => {
                        Error::Variable(format!("setting {}.{name}: {why}", m.name))
                    }
                    e => e,
                })?;
            }
            self.ports[i].write(s, &self.values)?;
            s.exit_init()?;
            self.ports[i].read(s, &mut self.values)?;
        }
        self.initialized = true;
        Ok(())
    }

    /// The names of every column of the full row (what [`Recorder::select`] picks from).
    pub fn signals(&self) -> &[String] {
        &self.full
    }

    /// The number of communication steps `N`; [`Master::step`] takes `k = 0..=N`.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The next communication point's index `k`.
    pub fn next(&self) -> usize {
        self.k
    }

    /// The communication step size.
    pub fn step_size(&self) -> f64 {
        self.step
    }

    /// The system (slaves and connections).
    pub fn system(&self) -> &System {
        &self.system
    }

    /// The system, mutable: set inputs that no connection feeds before a step.
    pub fn system_mut(&mut self) -> &mut System {
        &mut self.system
    }

    /// The recording so far.
    pub fn recorder(&self) -> &Recorder {
        &self.recorder
    }

    /// Communication point `k` = [`Master::next`] (module docs); allocates nothing.
    pub fn step(&mut self) -> Result<()> {
        if !self.initialized {
            return Err(Error::Experiment(
                "initialize the system before stepping".into(),
            ));
        }
        let (k, n, h) = (self.k, self.steps, self.step);
        if k > n {
            return Err(Error::Experiment(format!(
                "communication point {k} lies past the stop time (N = {n})"
            )));
        }
        let t = k as f64 * h;
        // whole rows are written in place in the recording, else into `row`
        let row = match self.recorder.next_row() {
            Some(row) => row,
            None => &mut self.row,
        };
        row[0] = t;
        let members = &mut self.system.members;
        // Gauss-Seidel reads each slave's outputs right after its step, Jacobi
        // after all stepped; both record a sampled slave after its read and a
        // continuous one before its step
        let gauss_seidel = self.algorithm == Algorithm::GaussSeidel;
        for (p, m) in self.ports.iter_mut().zip(members.iter_mut()) {
            let s = m.slave.as_mut();
            let sampled = m.timing == Timing::Sampled;
            p.write_step(s, &self.values, row)?;
            if !sampled {
                p.record_step(&self.values, row);
            }
            if sampled || k < n {
                do_step(s, self.on_discard, t, h, &mut self.retried)?;
                if gauss_seidel {
                    p.read(s, &mut self.values)?;
                }
            }
            if sampled && gauss_seidel {
                p.record_step(&self.values, row);
            }
        }
        if !gauss_seidel {
            for (p, m) in self.ports.iter_mut().zip(members.iter_mut()) {
                let sampled = m.timing == Timing::Sampled;
                if sampled || k < n {
                    p.read(m.slave.as_mut(), &mut self.values)?;
                }
                if sampled {
                    p.record_step(&self.values, row);
                }
            }
        }
        if self.recorder.whole_rows {
            self.recorder.commit_row();
        } else {
            self.recorder.push(&self.row);
        }
        self.k += 1;
        Ok(())
    }

    /// Steps every remaining communication point up to and including `N`.
    pub fn run(&mut self) -> Result<()> {
        while self.k <= self.steps {
            self.step()?;
        }
        Ok(())
    }

    /// The system, without terminating it: after a failed call, so the caller can
    /// `fmi2Reset` and reuse (or free) its slaves.
    pub fn into_system(self) -> System {
        self.system
    }

    /// `fmi2Terminate` on every slave; returns the system and the recording.
    pub fn terminate(mut self) -> Result<(System, Recorder)> {
        for m in &mut self.system.members {
            m.slave.terminate()?;
        }
        Ok((self.system, self.recorder))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn port(inputs: Vec<(Kind, usize)>, reals: usize) -> Port {
        Port {
            reals: Inputs {
                vrs: vec![0; reals],
                vals: (0..reals).map(|k| k as f64).collect(),
                src: vec![0; reals],
            },
            integers: Inputs {
                vrs: vec![9],
                vals: vec![7],
                src: vec![0],
            },
            booleans: Inputs::default(),
            inputs,
            real_vrs: vec![],
            bool_vrs: vec![],
            int_vrs: vec![],
            bools: vec![],
            ints: vec![],
            at: 0,
            col: 0,
            reals_only_inputs: false,
        }
    }

    #[test]
    fn inputs_are_recorded_as_one_slice_only_when_they_are_the_reals_in_order() {
        use Kind::{Integer, Real};
        assert!(port(vec![(Real, 0), (Real, 1)], 2).reals_only());
        assert!(!port(vec![(Real, 1), (Real, 0)], 2).reals_only());
        assert!(!port(vec![(Real, 0), (Integer, 0)], 1).reals_only());
        // both ways record the same row
        for mut p in [
            port(vec![(Real, 0), (Real, 1)], 2),
            port(vec![(Real, 1), (Integer, 0), (Real, 0)], 2),
        ] {
            let slow = {
                let mut row = vec![f64::NAN; p.width()];
                p.record(&[], &mut row);
                row
            };
            p.reals_only_inputs = p.reals_only();
            let mut row = vec![f64::NAN; p.width()];
            p.record(&[], &mut row);
            assert_eq!(row, slow);
        }
    }

    #[test]
    fn whole_rows_are_recorded_in_place_and_only_when_committed() {
        let full: Vec<String> = ["time", "a.x", "b.y"].map(String::from).to_vec();
        let mut whole = Recorder::all();
        whole.bind(&full, 1).unwrap();
        whole.next_row().unwrap().copy_from_slice(&[0.0, 1.0, 2.0]);
        whole.commit_row();
        // a step that fails leaves its row uncommitted
        whole.next_row().unwrap().copy_from_slice(&[9.0, 9.0, 9.0]);
        assert_eq!(whole.len(), 1);
        // past the rows it was sized for, the block grows
        whole.next_row().unwrap().copy_from_slice(&[1.0, 3.0, 4.0]);
        whole.commit_row();
        let rows: Vec<&[f64]> = whole.rows().collect();
        assert_eq!(rows, [[0.0, 1.0, 2.0], [1.0, 3.0, 4.0]]);
        assert_eq!(whole.row(1), Some(&[1.0, 3.0, 4.0][..]));
        let mut picked = Recorder::select(&["b.y"]);
        picked.bind(&full, 2).unwrap();
        assert!(picked.next_row().is_none());
        picked.push(&[0.0, 1.0, 2.0]);
        picked.push(&[1.0, 3.0, 4.0]);
        let (columns, table) = picked.into_table();
        assert_eq!(columns, ["time", "b.y"]);
        assert_eq!(table, [[0.0, 2.0], [1.0, 4.0]]);
    }

    #[test]
    fn no_recording_and_a_limited_one() {
        let full: Vec<String> = ["time", "a.x", "b.y"].map(String::from).to_vec();
        let mut none = Recorder::none();
        none.bind(&full, 1_000_000_000_000).unwrap();
        assert!(none.next_row().is_none());
        none.push(&[0.0, 1.0, 2.0]);
        assert!(none.is_empty() && none.columns().is_empty());
        let mut small = Recorder::all().limit(24);
        small.bind(&full, 1).unwrap();
        let e = Recorder::all()
            .limit(24)
            .bind(&full, 1_000_000_000_001)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1000000000001 rows x 3 columns would need 24.0 TB of memory, more than the 24 bytes allowed"),
            "{e}"
        );
        // past what any allocator gives: refused, not an abort
        let e = Recorder::all().bind(&full, usize::MAX / 2).unwrap_err();
        assert!(e.to_string().contains("the system refused it"), "{e}");
        assert_eq!(human_bytes(999), "999 bytes");
        assert_eq!(human_bytes(9_120_000), "9.12 MB");
        assert_eq!(human_bytes(456_000_000_000_456), "456 TB");
    }

    #[test]
    fn step_counts() {
        assert_eq!(step_count(3.0, 1e-3).unwrap(), 3000);
        assert_eq!(step_count(0.3, 0.1).unwrap(), 3);
        assert!(step_count(1.0, 0.3).is_err());
        assert!(step_count(1.0, 0.0).is_err());
    }
}
