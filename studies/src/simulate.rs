//! `nhwmm simulate-plant`: NhwmmPlant alone under a torque profile, through its
//! `.fmu` as an outside master runs it (rust-fmi), recording every input and output
//! at every communication point.

use crate::error::{Error, Result};
use crate::fmu::{Causality, Fmu, Slave};
use crate::table::Table;
pub use nhwmm_cosim::step_count;
use std::f64::consts::PI;
use std::path::PathBuf;

/// The plant's inputs, in the order the profiles give them.
pub const INPUTS: [&str; 6] = ["tau_R", "tau_L", "tau_1", "tau_2", "F_x", "F_y"];

/// The state columns (what the reference trajectory is compared on).
pub const STATES: [&str; 11] = [
    "x_c", "y_c", "phi", "theta_R", "theta_L", "theta_1", "theta_2", "dtheta_R", "dtheta_L",
    "dtheta_1", "dtheta_2",
];

/// The input signals of a plant-only run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Profile {
    /// The public reference case: constant tau_R = 0.3, tau_L = 0.1, tau_1 = 0.05,
    /// tau_2 = -0.02 N.m, no force (data/reference/case_i_const_torque.csv).
    Reference,
    /// Smooth and time-varying: the wheels drive forward and steer left then right,
    /// the arm joints swing; no force.
    Smooth,
}

impl Profile {
    /// `[tau_R, tau_L, tau_1, tau_2, F_x, F_y]` held over `[t, t + h)`.
    pub fn inputs(self, t: f64) -> [f64; 6] {
        match self {
            Self::Reference => [0.3, 0.1, 0.05, -0.02, 0.0, 0.0],
            Self::Smooth => {
                // accelerate for 3 s, brake for 3 s, steering left then right, arm swinging
                let drive = 0.3 * (2.0 * PI * t / 6.0).sin();
                let steer = 0.1 * (2.0 * PI * t / 3.0).sin();
                [
                    drive + steer,
                    drive - steer,
                    0.08 * (2.0 * PI * t / 2.0).sin(),
                    -0.04 * (2.0 * PI * t / 1.5).sin(),
                    0.0,
                    0.0,
                ]
            }
        }
    }

    /// The inputs in words, for the CSV header.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Reference => {
                "constant torques tau_R = 0.3, tau_L = 0.1, tau_1 = 0.05, tau_2 = -0.02 N.m; F = 0 (the public reference case)"
            }
            Self::Smooth => {
                "tau_R,L = 0.3 sin(2 pi t/6) +- 0.1 sin(2 pi t/3), tau_1 = 0.08 sin(2 pi t/2), tau_2 = -0.04 sin(2 pi t/1.5) N.m; F = 0"
            }
        }
    }
}

/// What a plant run needs.
#[derive(Debug, Clone)]
pub struct PlantRunOptions {
    /// the NhwmmPlant `.fmu`
    pub fmu: PathBuf,
    /// the stop time [s]
    pub stop: f64,
    /// the communication step [s]
    pub step: f64,
    /// the input signals
    pub profile: Profile,
    /// `NAME=VALUE` start values set before initialization.
    pub set: Vec<(String, String)>,
    /// the FMU's `loggingOn`
    pub logging_on: bool,
}

/// The geometry needed to draw the robot.
#[derive(Debug, Clone, Copy)]
pub struct Geometry {
    /// the plant's `b` [m]
    pub b: f64,
    /// the plant's `d` [m]
    pub d: f64,
    /// the plant's `r` [m]
    pub r: f64,
    /// the plant's `L_a` [m]
    pub l_a: f64,
    /// the plant's `L_1` [m]
    pub l_1: f64,
    /// the plant's `L_2` [m]
    pub l_2: f64,
}

impl Geometry {
    /// The robot's parameters with these lengths (the rest at their defaults: the
    /// drawing needs no more).
    pub fn params(&self) -> nhwmm_robot::Params {
        nhwmm_robot::Params {
            b: self.b,
            d: self.d,
            r: self.r,
            l_a: self.l_a,
            l_1: self.l_1,
            l_2: self.l_2,
            ..Default::default()
        }
    }

    /// Reads the lengths from an instantiated plant.
    pub fn read(s: &mut dyn Slave) -> Result<Self> {
        Ok(Self {
            b: s.get_real("b")?,
            d: s.get_real("d")?,
            r: s.get_real("r")?,
            l_a: s.get_real("L_a")?,
            l_1: s.get_real("L_1")?,
            l_2: s.get_real("L_2")?,
        })
    }
}

/// A finished plant run.
pub struct PlantRun {
    /// the recording, one row per communication point
    pub table: Table,
    /// the robot's lengths, for the drawing
    pub geometry: Geometry,
    /// Header lines for the CSV: what was run.
    pub comments: Vec<String>,
}

/// Runs the plant: inputs of row k are those held over `[t_k, t_k+1)` (the last row's
/// are unused), outputs of row k are those at `t_k`, `t_k = k h` (as the reference
/// file is laid out).
pub fn run_plant(opts: &PlantRunOptions) -> Result<PlantRun> {
    let fmu = Fmu::load(&opts.fmu)?;
    let n = step_count(opts.stop, opts.step)?;
    let h = opts.step;
    let mut s = fmu.instantiate("plant", opts.logging_on)?;
    s.setup(0.0, Some(opts.stop))?;
    for (name, value) in &opts.set {
        s.set_from_str(name, value)
            .map_err(Error::context(format!("setting {name} = {value}")))?;
    }
    let inputs = fmu.vrs(&INPUTS)?;
    let outputs: Vec<String> = fmu
        .with_causality(Causality::Output)
        .map(|v| v.name.clone())
        .collect();
    let output_vrs = fmu.vrs(&outputs)?;
    s.set_reals(&inputs, &opts.profile.inputs(0.0))?;
    s.exit_init()?;
    let geometry = Geometry::read(&mut s)?;

    let mut columns = vec!["time".to_owned()];
    columns.extend(INPUTS.iter().map(|c| c.to_string()));
    columns.extend(outputs.iter().cloned());
    let mut table = Table::new(columns);
    let mut y = vec![0.0; output_vrs.len()];
    for k in 0..=n {
        let t = k as f64 * h;
        let u = opts.profile.inputs(t);
        s.get_reals_into(&output_vrs, &mut y)?;
        let mut row = Vec::with_capacity(1 + u.len() + y.len());
        row.push(t);
        row.extend_from_slice(&u);
        row.extend_from_slice(&y);
        table.push(row);
        if k < n {
            s.set_reals(&inputs, &u)?;
            s.do_step(t, h)?;
        }
    }
    s.terminate()?;
    let mut comments = vec![
        format!(
            "NhwmmPlant ({}, GUID {}) run by nhwmm simulate-plant through rust-fmi",
            opts.fmu.display(),
            fmu.guid()
        ),
        format!("inputs: {}", opts.profile.describe()),
        format!(
            "t_end = {} s, dt_comm = {h} s, zero-order hold: the input in row k is held over [t_k, t_k+1); last row's input unused",
            opts.stop
        ),
    ];
    if !opts.set.is_empty() {
        comments.push(format!(
            "start values: {}",
            opts.set
                .iter()
                .map(|(n, v)| format!("{n}={v}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Ok(PlantRun {
        table,
        geometry,
        comments,
    })
}

/// The largest absolute difference of the state columns of `run` and `reference` over
/// the rows with equal times: `(error, column, time, rows compared)`.
pub fn compare(run: &Table, reference: &Table) -> Result<(f64, String, f64, usize)> {
    let (rt, ft) = (run.col("time")?, reference.col("time")?);
    let mut worst = (0.0f64, String::new(), 0.0);
    let mut rows = 0;
    for (a, b) in run.rows.iter().zip(&reference.rows) {
        if (a[rt] - b[ft]).abs() > 1e-12 {
            break;
        }
        rows += 1;
        for c in STATES {
            let e = (a[run.col(c)?] - b[reference.col(c)?]).abs();
            if e > worst.0 || e.is_nan() {
                worst = (e, c.to_owned(), a[rt]);
            }
        }
    }
    Ok((worst.0, worst.1, worst.2, rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_profile_starts_at_rest_and_stays_bounded() {
        let u0 = Profile::Smooth.inputs(0.0);
        assert!(u0.iter().all(|x| *x == 0.0));
        for k in 0..10_000 {
            let u = Profile::Smooth.inputs(k as f64 * 1e-3);
            assert!(u.iter().all(|x| x.abs() <= 0.4));
        }
    }
}
