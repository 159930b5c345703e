//! Wall-clock time of the longest step one `fmi2DoStep` may take
//! (`MAX_SUBSTEPS_PER_CALL` internal steps at the default `max_substep`), the
//! number behind that bound in docs/conventions.md:
//! `cargo run --release -p nhwmm-plant --example longest_step`.

use fmi_layer::{Logger, Model, Values};
use nhwmm_plant::variables::{model_info, MAX_SUBSTEPS_PER_CALL, VAR};
use nhwmm_plant::Plant;
use std::time::Instant;

fn main() {
    let log = Logger::silent();
    let mut values = Values::from_starts(&model_info());
    for (v, x) in [
        (VAR.inputs.tau_R, 0.3),
        (VAR.inputs.tau_L, 0.1),
        (VAR.inputs.tau_1, 0.05),
    ] {
        values.set_real(v, x);
    }
    let h = MAX_SUBSTEPS_PER_CALL * values.real(VAR.max_substep);
    let mut times = Vec::new();
    for _ in 0..7 {
        let mut plant = Plant::configure(&mut values.clone(), 0.0, &log).unwrap();
        let mut v = values.clone();
        let start = Instant::now();
        plant.do_step(&mut v, 0.0, h, &log).unwrap();
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!(
        "one step of h = {h} s ({MAX_SUBSTEPS_PER_CALL} internal steps): median {:.1} ms of 7 ({:.2} us per internal step; min {:.1} ms, max {:.1} ms)",
        median * 1e3,
        median / MAX_SUBSTEPS_PER_CALL * 1e6,
        times[0] * 1e3,
        times[times.len() - 1] * 1e3
    );
}
