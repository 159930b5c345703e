//! `plant-steps N [FMU]`: instantiates NhwmmPlant from its `.fmu` and runs N
//! communication steps of 1 ms (set the 6 inputs, fmi2DoStep, get every output), for
//! `valgrind --tool=callgrind`: the instructions of one step are
//! `(Ir(N) - Ir(0)) / N`. See docs/benchmarks.md.

use anyhow::Result;
use clap::Parser;
use fmi::fmi2::schema::Causality;
use nhwmm_tools::fmu::Fmu;
use nhwmm_tools::simulate::INPUTS;
use nhwmm_tools::workspace::{find_manifest, Workspace};
use std::path::PathBuf;

/// Steps NhwmmPlant N times at 1 ms through its C ABI (set the 6 inputs,
/// fmi2DoStep, get every output) and prints a checksum: the loop whose instructions
/// `valgrind --tool=callgrind` counts per step, (Ir(N) - Ir(0)) / N
/// (docs/benchmarks.md).
#[derive(Parser)]
#[command(name = "plant-steps", version)]
struct Args {
    /// Communication steps to take.
    n: usize,
    /// The FMU [default: dist/NhwmmPlant.fmu of the checkout at or above the
    /// current directory].
    fmu: Option<PathBuf>,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let path = match args.fmu {
        Some(p) => p,
        None => Workspace::discover(&find_manifest(None)?)?.dist_fmu("NhwmmPlant"),
    };
    let fmu = Fmu::load(&path)?;
    let inputs = fmu.vrs(&INPUTS)?;
    let outputs: Vec<u32> = fmu
        .with_causality(Causality::Output)
        .map(|v| v.vr)
        .collect();
    let mut s = fmu.instantiate("plant", false)?;
    s.setup(0.0, None)?;
    s.exit_init()?;
    let h = 1e-3;
    let mut y = vec![0.0; outputs.len()];
    let mut checksum = 0.0;
    for k in 0..args.n {
        let t = k as f64 * h;
        let w = (2.0 * std::f64::consts::PI * t).sin();
        s.set_reals(&inputs, &[0.3 * w, 0.1 * w, 0.05 * w, -0.02 * w, 0.0, 0.0])?;
        s.do_step(t, h)?;
        s.get_reals_into(&outputs, &mut y)?;
        checksum += y[0];
    }
    println!("{} steps, checksum {checksum}", args.n);
    Ok(())
}
