//! The system: slaves in their step order and the connections between them, each
//! checked when it is made (an output to an input, the same type and unit, every
//! input fed at most once).

use crate::slave::{Causality, Kind, Slave, Variable};
use crate::{Error, Result};

/// When a slave's outputs are valid, relative to its `fmi2DoStep(t_k, h)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// The FMI reading: after `doStep(t_k, h)` the outputs are those at `t_{k+1}`
    /// (a plant). Recorded before its step; not stepped past the stop time, which
    /// it is given in `fmi2SetupExperiment`.
    Continuous,
    /// Sampled-data: `doStep(t_k, h)` samples its inputs at `t_k` and its outputs
    /// are held over `[t_k, t_{k+1})` (a controller, a board). Recorded after its
    /// step; steps once more at the stop time for the last sample, so it gets no
    /// stop time.
    Sampled,
}

/// A slave of the system, by the order it was added in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SlaveId(pub(crate) usize);

impl SlaveId {
    /// Its position in the step order.
    pub fn index(self) -> usize {
        self.0
    }
}

/// A checked connection `from.output -> to.input`.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// the source slave
    pub from: SlaveId,
    /// the source output
    pub output: Variable,
    /// the fed slave
    pub to: SlaveId,
    /// the fed input
    pub input: Variable,
}

pub(crate) struct Member {
    /// what names it in the system: columns, connections, errors of the graph
    pub(crate) name: String,
    pub(crate) slave: Box<dyn Slave>,
    pub(crate) timing: Timing,
    pub(crate) starts: Vec<(String, crate::Value)>,
}

/// Slaves, in step order, with their start values and connections.
#[derive(Default)]
pub struct System {
    pub(crate) members: Vec<Member>,
    pub(crate) connections: Vec<Connection>,
}

fn unit_text(u: &Option<String>) -> &str {
    u.as_deref().unwrap_or("no unit")
}

impl System {
    /// An empty system.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `slave` after those already added: the Gauss-Seidel master steps the
    /// slaves in this order. Its instance name names it in the system (the columns
    /// `<name>.<variable>`, connections, [`System::find`]) and must be unique here.
    pub fn add(&mut self, slave: Box<dyn Slave>, timing: Timing) -> Result<SlaveId> {
        let name = slave.instance_name().to_owned();
        self.add_as(&name, slave, timing)
    }

    /// [`System::add`], named `name` in the system instead of by its instance name:
    /// runs whose instances need names unique beyond one system (many runs in one
    /// process) keep the same columns.
    pub fn add_as(&mut self, name: &str, slave: Box<dyn Slave>, timing: Timing) -> Result<SlaveId> {
        if self.members.iter().any(|m| m.name == name) {
            return Err(Error::Graph(format!(
                "two slaves are called {name}: names in a system must be unique"
            )));
        }
        self.members.push(Member {
            name: name.to_owned(),
            slave,
            timing,
            starts: Vec::new(),
        });
        Ok(SlaveId(self.members.len() - 1))
    }

    /// The name of slave `id` in the system.
    pub fn name(&self, id: SlaveId) -> Result<&str> {
        Ok(&self.member(id)?.name)
    }

    fn member(&self, id: SlaveId) -> Result<&Member> {
        self.members
            .get(id.0)
            .ok_or_else(|| Error::Graph(format!("no slave {} in this system", id.0)))
    }

    /// The slave `id`.
    pub fn slave(&self, id: SlaveId) -> Result<&dyn Slave> {
        Ok(self.member(id)?.slave.as_ref())
    }

    /// The slave `id`, mutable (to set or read variables outside the master).
    pub fn slave_mut(&mut self, id: SlaveId) -> Result<&mut dyn Slave> {
        let n = self.members.len();
        match self.members.get_mut(id.0) {
            Some(m) => Ok(m.slave.as_mut()),
            None => Err(Error::Graph(format!("no slave {} (of {n})", id.0))),
        }
    }

    /// The slave called `name`.
    pub fn find(&self, name: &str) -> Option<SlaveId> {
        self.members
            .iter()
            .position(|m| m.name == name)
            .map(SlaveId)
    }

    /// The slaves in step order.
    pub fn ids(&self) -> impl Iterator<Item = SlaveId> {
        (0..self.members.len()).map(SlaveId)
    }

    /// A start value, set in initialization mode in the order given (after
    /// `fmi2EnterInitializationMode`, before the inputs); the variable must exist
    /// and have the value's type.
    pub fn set_start(&mut self, id: SlaveId, name: &str, value: crate::Value) -> Result<()> {
        let v = self.member(id)?.slave.variable(name)?;
        if v.kind != value.kind() {
            return Err(Error::Variable(format!(
                "{}.{name} is a {:?}; cannot start it at {value:?}",
                self.members[id.0].name, v.kind
            )));
        }
        self.members[id.0].starts.push((name.to_owned(), value));
        Ok(())
    }

    /// [`System::set_start`] from text, parsed according to the variable's type.
    pub fn set_start_str(&mut self, id: SlaveId, name: &str, text: &str) -> Result<()> {
        let kind = self.member(id)?.slave.variable(name)?.kind;
        let value = crate::Value::parse(kind, text)
            .map_err(|e| Error::Variable(format!("{}.{name}: {e}", self.members[id.0].name)))?;
        self.set_start(id, name, value)
    }

    /// Connects `from.output` to `to.input`, refusing anything but an output to an
    /// input of the same type (Real, Integer or Boolean) and unit, and a second
    /// source for an input.
    pub fn connect(&mut self, from: SlaveId, output: &str, to: SlaveId, input: &str) -> Result<()> {
        let (src, dst) = (self.member(from)?, self.member(to)?);
        let (a, b) = (&src.name, &dst.name);
        let what = format!("{a}.{output} -> {b}.{input}");
        let refuse = |why: String| Err(Error::Graph(format!("connection {what}: {why}")));
        let out = src.slave.variable(output)?.clone();
        let inp = dst.slave.variable(input)?.clone();
        if out.causality != Causality::Output {
            return refuse(format!(
                "{a}.{output} is not an output (causality {:?})",
                out.causality
            ));
        }
        if inp.causality != Causality::Input {
            return refuse(format!(
                "{b}.{input} is not an input (causality {:?})",
                inp.causality
            ));
        }
        if out.kind != inp.kind {
            return refuse(format!(
                "types differ: {:?} output, {:?} input",
                out.kind, inp.kind
            ));
        }
        if out.kind == Kind::String {
            return refuse("String connections are not supported".into());
        }
        if out.unit != inp.unit {
            return refuse(format!(
                "units differ: {} output, {} input",
                unit_text(&out.unit),
                unit_text(&inp.unit)
            ));
        }
        if let Some(c) = self
            .connections
            .iter()
            .find(|c| c.to == to && c.input.vr == inp.vr)
        {
            let first = &self.members[c.from.0].name;
            return refuse(format!(
                "{b}.{input} is already fed by {first}.{}",
                c.output.name
            ));
        }
        self.connections.push(Connection {
            from,
            output: out,
            to,
            input: inp,
        });
        Ok(())
    }

    /// Every connection, in the order made.
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// The slaves, in step order, for reuse (`fmi2Reset` them first): the
    /// connections and start values are dropped.
    pub fn into_slaves(self) -> Vec<Box<dyn Slave>> {
        self.members.into_iter().map(|m| m.slave).collect()
    }
}
