//! What NhwmmContactPlant's step costs against MuJoCo's own (docs/benchmarks.md §7).
//!
//! - `cargo bench -p nhwmm-tools --bench contact_cost`: the model's 1 ms step
//!   (`fmi_layer::Model::do_step` in process, the reference case's torques: ten MuJoCo
//!   steps with the tyre, then the outputs) and `mj_step` alone, as many steps, on
//!   the same MuJoCo model (the same MJCF and time step, the same torques: the
//!   wheels spin on the frictionless contacts), alternating in blocks;
//!   medians over the blocks and their ratio.
//! - `cargo bench -p nhwmm-tools --bench contact_cost -- table`: the speed/accuracy
//!   table over the MuJoCo step (`max_substep`) and the contact stiffness
//!   (`solref_timeconst`): the largest distance of the base CM and the end-effector
//!   from NhwmmPlant's over 3 s of the public reference case at mu = 2, the wheels'
//!   contact stiffness (load over penetration, after 1 s), and the median time of a
//!   1 ms step over those 3 s.

use fmi_layer::{Logger, Model, Values};
use nhwmm_contact_plant::compare::{self, Run};
use nhwmm_contact_plant::ContactPlant;
use nhwmm_studies::simulate::Profile;
use std::hint::black_box;
use std::time::Instant;

const H: f64 = compare::H;
/// communication steps per block, blocks per kind
const BLOCK: usize = 20;
const BLOCKS: usize = 401;

fn blocks() -> usize {
    std::env::var("NHWMM_BLOCKS")
        .ok()
        .and_then(|b| b.parse().ok())
        .unwrap_or(BLOCKS)
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

fn cost() {
    let info = ContactPlant::model_info();
    let log = Logger::silent();
    let mut values = Values::from_starts(&info);
    let mut plant = ContactPlant::configure(&mut values, 0.0, &log).unwrap();
    let mut raw_values = Values::from_starts(&info);
    let mut raw = ContactPlant::configure(&mut raw_values, 0.0, &log).unwrap();
    let per_step = (H / plant.contact().step).round() as usize;
    let inputs = compare::INPUTS.map(|n| fmi_layer::declare::find::<f64>(&info, n).unwrap());
    let (mut model, mut mujoco) = (Vec::new(), Vec::new());
    let mut k = 0usize;
    for _ in 0..blocks() {
        let start = Instant::now();
        for _ in 0..BLOCK {
            for (vr, x) in inputs.iter().zip(Profile::Reference.inputs(k as f64 * H)) {
                values.set_real(*vr, x);
            }
            plant.do_step(&mut values, k as f64 * H, H, &log).unwrap();
            k += 1;
        }
        model.push(start.elapsed().as_secs_f64() / BLOCK as f64);
        let start = Instant::now();
        for _ in 0..BLOCK {
            let u = Profile::Reference.inputs(k as f64 * H);
            raw.raw_steps(per_step, [u[0], u[1], u[2], u[3]]).unwrap();
        }
        mujoco.push(start.elapsed().as_secs_f64() / BLOCK as f64);
    }
    black_box(values.real(inputs[0]));
    let ratios = model.iter().zip(&mujoco).map(|(a, b)| a / b).collect();
    let (m, j) = (median(model), median(mujoco));
    println!(
        "1 ms step ({per_step} MuJoCo steps of {} s), medians of {} blocks of {BLOCK}:",
        plant.contact().step,
        blocks()
    );
    println!("  NhwmmContactPlant model do_step   {:8.2} us", m * 1e6);
    println!(
        "  mj_step x {per_step:<3} on the same model  {:8.2} us",
        j * 1e6
    );
    println!(
        "  ratio {:.3} (of the medians), {:.3} (median of the blocks' ratios)",
        m / j,
        median(ratios)
    );
}

fn table() {
    println!("| max_substep [s] | solref_timeconst [s] | wheel stiffness [N/m] | base gap [m] | end-effector gap [m] | us per 1 ms step |");
    println!("|---|---|---|---|---|---|");
    let steps = [5e-5, 1e-4, 2e-4, 5e-4, 1e-3];
    let consts = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3];
    for dt in steps {
        for tc in consts
            .iter()
            .copied()
            .filter(|&tc| tc >= 2.0 * dt * (1.0 - 1e-12))
        {
            let set = [("max_substep", dt), ("solref_timeconst", tc)];
            let (base, ee) = compare::gap(|t| Profile::Reference.inputs(t), &set, 3.0);
            let mut run = Run::<ContactPlant>::new(&set);
            let mut times = Vec::new();
            let mut stiffness = 0.0;
            for k in 0..3000 {
                let u = Profile::Reference.inputs(k as f64 * H);
                let start = Instant::now();
                run.step(u);
                times.push(start.elapsed().as_secs_f64());
                if k == 999 {
                    let c = run.model.contacts();
                    stiffness = (c.normal[0] / c.depth[0]).min(c.normal[1] / c.depth[1]);
                }
            }
            println!(
                "| {dt:e} | {tc:e} | {stiffness:.1e} | {base:.2e} | {ee:.2e} | {:.1} |",
                median(times) * 1e6
            );
        }
    }
}

fn main() {
    // cargo bench passes `--bench`
    if std::env::args().any(|a| a == "table") {
        table();
    } else {
        cost();
    }
}
