//! The Gauss-Seidel co-simulation master: the packaged `.fmu` files loaded through
//! rust-fmi ([`crate::fmu`]) as an outside tool loads them, wired by
//! [`crate::coupling`], stepped at a fixed communication step (docs/cosimulation.md).
//!
//! Per communication step `k` (`t_k = k h`), for each FMU in [`Boards::step_order`]
//! (controller, [gateway,] plant): set its inputs from the latest outputs of their
//! sources, `fmi2DoStep(t_k, h)`, read its outputs. So the controller samples the
//! plant's state at `t_k` and the plant integrates `[t_k, t_{k+1})` under the torques
//! the controller computed from it; no step of delay.
//!
//! The loop allocates nothing: value references, value buffers and the whole
//! recording (one flat `Vec<f64>` of `(n + 1) x columns`) are sized before it starts.

use crate::coupling::Role;
use crate::fmu::{Fmu, Kind, Slave};
use crate::scenario::{Variant, STEP};
use crate::simulate::step_count;
use crate::table::Table;
use anyhow::{bail, Context, Result};
use fmi::fmi2::schema::Causality;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the `.fmu` files are.
#[derive(Debug, Clone)]
pub struct FmuPaths {
    pub dist: PathBuf,
}

impl FmuPaths {
    pub fn path(&self, role: Role) -> PathBuf {
        self.dist.join(format!("{}.fmu", role.id()))
    }

    pub fn load(&self, role: Role) -> Result<Fmu> {
        let p = self.path(role);
        if !p.exists() {
            bail!("{} does not exist: run `nhwmm package` first", p.display());
        }
        Fmu::load(&p)
    }
}

/// One FMU of the run and its preallocated exchange buffers.
struct Component {
    role: Role,
    slave: Slave,
    /// connected inputs: value references, the values set before each step, and
    /// where each comes from (an index into [`Master::reals`])
    in_vrs: Vec<u32>,
    in_vals: Vec<f64>,
    in_src: Vec<usize>,
    /// every Real output, read after each step into `Master::reals[real_at..]`
    real_vrs: Vec<u32>,
    real_at: usize,
    /// Boolean and Integer outputs (recorded, not exchanged)
    bool_vrs: Vec<u32>,
    int_vrs: Vec<u32>,
    discrete: Vec<i32>,
    /// first CSV column of this component
    col: usize,
}

impl Component {
    fn width(&self) -> usize {
        self.in_vrs.len() + self.real_vrs.len() + self.discrete.len()
    }

    fn read_outputs(&mut self, reals: &mut [f64]) -> Result<()> {
        let n = self.real_vrs.len();
        self.slave
            .get_reals_into(&self.real_vrs, &mut reals[self.real_at..self.real_at + n])?;
        let nb = self.bool_vrs.len();
        if nb > 0 {
            self.slave
                .get_booleans_into(&self.bool_vrs, &mut self.discrete[..nb])?;
        }
        if !self.int_vrs.is_empty() {
            self.slave
                .get_integers_into(&self.int_vrs, &mut self.discrete[nb..])?;
        }
        Ok(())
    }

    fn set_inputs(&mut self, reals: &[f64]) -> Result<()> {
        for (v, &s) in self.in_vals.iter_mut().zip(&self.in_src) {
            *v = reals[s];
        }
        if !self.in_vrs.is_empty() {
            self.slave.set_reals(&self.in_vrs, &self.in_vals)?;
        }
        Ok(())
    }

    /// Copies inputs, Real and discrete outputs into one row of the recording.
    fn record(&self, reals: &[f64], row: &mut [f64]) {
        let row = &mut row[self.col..self.col + self.width()];
        let (ins, rest) = row.split_at_mut(self.in_vals.len());
        ins.copy_from_slice(&self.in_vals);
        let (outs, disc) = rest.split_at_mut(self.real_vrs.len());
        outs.copy_from_slice(&reals[self.real_at..self.real_at + self.real_vrs.len()]);
        for (d, &x) in disc.iter_mut().zip(&self.discrete) {
            *d = f64::from(x);
        }
    }
}

/// How long the parts of a run took.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Timing {
    /// loading (unzip) and instantiation
    pub load_s: f64,
    /// initialization mode of every FMU
    pub init_s: f64,
    /// the stepping loop alone (exchange, doSteps, recording into memory)
    pub stepping_s: f64,
    pub steps: usize,
}

impl Timing {
    /// Simulated time over stepping time.
    pub fn real_time_factor(&self) -> f64 {
        self.steps as f64 * STEP / self.stepping_s
    }
}

/// A finished run: the recording and what it cost.
pub struct Run {
    pub variant: Variant,
    pub table: Table,
    pub comments: Vec<String>,
    pub timing: Timing,
    /// steps on which the controller reported `fault` (torques zeroed)
    pub faults: usize,
}

/// A set-up co-simulation, ready to step.
pub struct Master {
    variant: Variant,
    components: Vec<Component>,
    /// every component's Real outputs, the values exchanged
    reals: Vec<f64>,
    columns: Vec<String>,
    steps: usize,
    data: Vec<f64>,
    timing: Timing,
}

fn real_outputs(fmu: &Fmu) -> Vec<(String, u32, Kind)> {
    fmu.with_causality(Causality::Output)
        .map(|v| (v.name.clone(), v.vr, v.kind))
        .collect()
}

impl Master {
    /// Loads and instantiates the FMUs of `variant.boards`, sets the variant's start
    /// values and initializes them (see [`Master::initialize`]).
    pub fn new(variant: &Variant, paths: &FmuPaths) -> Result<Self> {
        let started = Instant::now();
        let order = variant.boards.step_order();
        let connections = variant.boards.connections();
        let mut components = Vec::with_capacity(order.len());
        let mut reals_len = 0;
        let mut columns = vec!["time".to_owned()];
        for &role in order {
            let fmu = paths.load(role)?;
            let slave = fmu.instantiate(role.id(), false)?;
            let outs = real_outputs(&fmu);
            let mut c = Component {
                role,
                slave,
                in_vrs: vec![],
                in_vals: vec![],
                in_src: vec![],
                real_vrs: vec![],
                real_at: reals_len,
                bool_vrs: vec![],
                int_vrs: vec![],
                discrete: vec![],
                col: 0,
            };
            let mut discrete_names = vec![];
            for (name, vr, kind) in &outs {
                match kind {
                    Kind::Real => c.real_vrs.push(*vr),
                    Kind::Boolean => {
                        c.bool_vrs.push(*vr);
                        discrete_names.push(name.clone());
                    }
                    Kind::Integer | Kind::String => {}
                }
            }
            // Integers after Booleans, as `discrete` holds them
            for (name, vr, kind) in &outs {
                if *kind == Kind::Integer {
                    c.int_vrs.push(*vr);
                    discrete_names.push(name.clone());
                }
            }
            reals_len += c.real_vrs.len();
            c.discrete = vec![0; discrete_names.len()];
            for x in connections.iter().filter(|x| x.to == role) {
                c.in_vrs.push(fmu.vr(x.input)?);
                columns.push(format!("{}.{}", role.id(), x.input));
            }
            c.in_vals = vec![0.0; c.in_vrs.len()];
            columns.extend(
                outs.iter()
                    .filter(|o| o.2 == Kind::Real)
                    .map(|o| format!("{}.{}", role.id(), o.0)),
            );
            columns.extend(discrete_names.iter().map(|n| format!("{}.{n}", role.id())));
            components.push(c);
        }
        // sources: an output's index in `reals`
        let mut col = 1;
        for i in 0..components.len() {
            let role = components[i].role;
            let mut src = vec![];
            for x in connections.iter().filter(|x| x.to == role) {
                let from = components
                    .iter()
                    .find(|c| c.role == x.from)
                    .context("connection from an FMU not in the run")?;
                let vr = from.slave.fmu().vr(x.output)?;
                let k = from
                    .real_vrs
                    .iter()
                    .position(|v| *v == vr)
                    .with_context(|| format!("{} is not an output of {}", x.output, x.from.id()))?;
                src.push(from.real_at + k);
            }
            components[i].in_src = src;
            components[i].col = col;
            col += components[i].width();
        }
        debug_assert_eq!(col, columns.len());
        let steps = step_count(variant.stop, STEP)?;
        let mut m = Self {
            variant: variant.clone(),
            components,
            reals: vec![0.0; reals_len],
            data: vec![f64::NAN; (steps + 1) * columns.len()],
            columns,
            steps,
            timing: Timing {
                load_s: started.elapsed().as_secs_f64(),
                steps,
                ..Default::default()
            },
        };
        let started = Instant::now();
        m.initialize()?;
        m.timing.init_s = started.elapsed().as_secs_f64();
        Ok(m)
    }

    /// Initialization in reverse step order (plant, [gateway,] controller): each FMU
    /// gets its start values, then its inputs from the outputs of the FMUs already
    /// initialized, then `fmi2ExitInitializationMode`, then its outputs are read. So
    /// the controller's initial-measurement check sees the plant's (or the gateway's)
    /// initial outputs. The plant gets the stop time; the controller and gateway take
    /// one more sample at `t_N` (the last CSV row) and get none.
    fn initialize(&mut self) -> Result<()> {
        for i in (0..self.components.len()).rev() {
            let stop = self.variant.stop;
            let c = &mut self.components[i];
            let is_plant = c.role == Role::Plant;
            c.slave.setup(0.0, is_plant.then_some(stop))?;
            for (name, value) in self.variant.parameters(c.role) {
                c.slave
                    .set(name, &value)
                    .with_context(|| format!("setting {}.{name}", c.role.id()))?;
            }
            for (name, text) in self.variant.overrides_of(c.role) {
                c.slave
                    .set_from_str(name, text)
                    .with_context(|| format!("setting {}.{name} = {text}", c.role.id()))?;
            }
            c.set_inputs(&self.reals)?;
            c.slave.exit_init()?;
            c.read_outputs(&mut self.reals)?;
        }
        Ok(())
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The number of communication steps `N`; [`Master::step`] takes `k = 0..=N`.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Communication step `k`: records row `k` = `t_k`, the inputs each FMU got for
    /// `doStep(t_k)`, the controller's and gateway's outputs of that step and the
    /// plant's state at `t_k`. At `k = N` the controller (and gateway) take a last
    /// sample at the stop time; the plant is not stepped past it. Allocates nothing.
    pub fn step(&mut self, k: usize) -> Result<()> {
        let width = self.columns.len();
        let n = self.steps;
        let t = k as f64 * STEP;
        let row = &mut self.data[k * width..(k + 1) * width];
        row[0] = t;
        for c in self.components.iter_mut() {
            c.set_inputs(&self.reals)?;
            if c.role.outputs_are_state() {
                c.record(&self.reals, row);
                if k < n {
                    c.slave.do_step(t, STEP)?;
                    c.read_outputs(&mut self.reals)?;
                }
            } else {
                c.slave.do_step(t, STEP)?;
                c.read_outputs(&mut self.reals)?;
                c.record(&self.reals, row);
            }
        }
        Ok(())
    }

    /// Steps `[0, stop]` ([`Master::step`] for `k = 0..=N`), then terminates the FMUs.
    pub fn run(mut self) -> Result<Run> {
        let started = Instant::now();
        for k in 0..=self.steps {
            self.step(k)?;
        }
        self.timing.stepping_s = started.elapsed().as_secs_f64();
        for c in self.components.iter_mut() {
            c.slave.terminate()?;
        }
        let width = self.columns.len();
        let faults = self.fault_index().map_or(0, |i| {
            self.data
                .chunks_exact(width)
                .filter(|r| r[i] != 0.0)
                .count()
        });
        let comments = self.comments();
        let Master {
            variant,
            columns,
            data,
            timing,
            ..
        } = self;
        let rows = data.chunks_exact(width).map(<[f64]>::to_vec).collect();
        Ok(Run {
            variant,
            table: Table { columns, rows },
            comments,
            timing,
            faults,
        })
    }

    fn fault_index(&self) -> Option<usize> {
        let name = format!("{}.fault", Role::Controller.id());
        self.columns.iter().position(|c| *c == name)
    }

    fn comments(&self) -> Vec<String> {
        let mut v = vec![
            format!(
                "{} run by `nhwmm run` (Gauss-Seidel master through rust-fmi, docs/cosimulation.md)",
                self.variant.describe()
            ),
            format!(
                "step order per communication step: {}",
                self.components
                    .iter()
                    .map(|c| c.role.id())
                    .collect::<Vec<_>>()
                    .join(" -> ")
            ),
        ];
        for c in &self.components {
            let f = c.slave.fmu();
            v.push(format!(
                "{}: {} (GUID {}); start values: {}",
                c.role.id(),
                f.path().display(),
                f.guid(),
                self.variant
                    .parameters(c.role)
                    .iter()
                    .map(|(n, x)| format!("{n}={}", crate::fmu::value_text(x)))
                    .chain(
                        self.variant
                            .overrides_of(c.role)
                            .map(|(n, x)| format!("{n}={x}"))
                    )
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        v.push(
            "row k: t_k = k h; <FMU>.<input> = the value set before doStep(t_k); controller and gateway outputs = those of doStep(t_k), held over [t_k, t_k+1); plant outputs = its state at t_k; Booleans as 0/1; the last row's inputs to the plant are not applied".into(),
        );
        v
    }
}

/// Loads, initializes and runs `variant`.
pub fn run(variant: &Variant, paths: &FmuPaths) -> Result<Run> {
    Master::new(variant, paths)?.run()
}

/// Writes the recording of `run` to `<dir>/<variant>.csv`.
pub fn write_csv(run: &Run, dir: &Path) -> Result<PathBuf> {
    let p = dir.join(format!("{}.csv", run.variant.name()));
    run.table.write_csv(&p, &run.comments)?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::Boards;

    #[test]
    fn boards_without_a_plant_need_no_plant_fmu() {
        assert!(!Boards::Link.step_order().contains(&Role::Plant));
        assert!(Role::Plant.outputs_are_state());
        assert!(!Role::Gateway.outputs_are_state());
    }
}
