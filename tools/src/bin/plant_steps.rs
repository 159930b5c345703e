//! `plant-steps N [FMU]`: instantiates NhwmmPlant from its `.fmu` and runs N
//! communication steps of 1 ms (set the 6 inputs, fmi2DoStep, get every output), for
//! `valgrind --tool=callgrind`: the instructions of one step are
//! `(Ir(N) - Ir(0)) / N`. See docs/benchmarks.md.

use anyhow::{Context, Result};
use fmi::fmi2::schema::Causality;
use nhwmm_tools::fmu::Fmu;
use nhwmm_tools::simulate::INPUTS;
use nhwmm_tools::workspace::{default_manifest, Workspace};

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let n: usize = args
        .next()
        .context("usage: plant-steps N [FMU]")?
        .parse()
        .context("N must be a number")?;
    let path = match args.next() {
        Some(p) => p.into(),
        None => Workspace::discover(&default_manifest())?.dist_fmu("NhwmmPlant"),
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
    for k in 0..n {
        let t = k as f64 * h;
        let w = (2.0 * std::f64::consts::PI * t).sin();
        s.set_reals(&inputs, &[0.3 * w, 0.1 * w, 0.05 * w, -0.02 * w, 0.0, 0.0])?;
        s.do_step(t, h)?;
        s.get_reals_into(&outputs, &mut y)?;
        checksum += y[0];
    }
    println!("{n} steps, checksum {checksum}");
    Ok(())
}
