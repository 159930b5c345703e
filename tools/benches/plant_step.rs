//! Time of one 1 ms communication step of NhwmmPlant.
//!
//! - `c_abi/*`: through the packaged `dist/NhwmmPlant.fmu` (or `$NHWMM_FMU`), loaded by
//!   rust-fmi and called through the FMI 2.0 C ABI, as an outside master does; with
//!   and without setting the 6 inputs and reading the 20 outputs around `fmi2DoStep`.
//! - `c_abi_floor/set6_do_step_get20`: the same loop on the NhwmmFloor FMU (the plant's
//!   interface, no physics; `target/bench-fmus/NhwmmFloor.fmu` or `$NHWMM_FLOOR_FMU`,
//!   skipped if absent): what the C ABI, the FMI layer and rust-fmi cost.
//! - `local/set6_do_step_get20`: the same loop on an in-process instance
//!   (nhwmm-cosim's `LocalSlave`: the FMI layer's state machine and checks, no C ABI,
//!   no rust-fmi).
//! - `model/do_step`: `nhwmm_plant::Plant` through the `fmi_layer::Model` trait, in
//!   process, without the C ABI and the FMI state machine: what the physics costs.
//! - `contact/c_abi/set6_do_step_get26`, `contact/model/do_step`: the same two for
//!   NhwmmContactPlant (`dist/NhwmmContactPlant.fmu`, skipped if absent; ten MuJoCo
//!   steps of 0.1 ms per 1 ms step at the defaults), its 26 Real outputs read.
//!
//! Run with `cargo bench -p nhwmm-tools --bench plant_step` after `nhwmm package`
//! (`tools/bench.sh` does both).

use criterion::{criterion_group, criterion_main, Criterion};
use fmi_layer::{Logger, Model, Values};
use nhwmm_contact_plant::ContactPlant;
use nhwmm_cosim::local::LocalSlave;
use nhwmm_cosim::Kind;
use nhwmm_plant::variables::VAR;
use nhwmm_plant::Plant;
use nhwmm_tools::fmu::{Causality, Fmu, Slave};
use nhwmm_tools::simulate::INPUTS;
use nhwmm_tools::workspace::{default_manifest, Workspace};
use std::hint::black_box;
use std::path::PathBuf;

const H: f64 = 1e-3;

/// Bounded torques, so that arbitrarily many steps keep the state moderate.
fn torques(k: u64) -> [f64; 6] {
    let w = (2.0 * std::f64::consts::PI * k as f64 * H).sin();
    [0.3 * w, 0.1 * w, 0.05 * w, -0.02 * w, 0.0, 0.0]
}

fn fmu_path() -> PathBuf {
    std::env::var_os("NHWMM_FMU")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Workspace::discover(&default_manifest())
                .expect("cargo metadata")
                .dist_fmu("NhwmmPlant")
        })
}

fn floor_path() -> PathBuf {
    std::env::var_os("NHWMM_FLOOR_FMU")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Workspace::discover(&default_manifest())
                .expect("cargo metadata")
                .target_dir
                .join("bench-fmus/NhwmmFloor.fmu")
        })
}

/// set 6 inputs, doStep, get every output, on the FMU at `path`
fn master_loop(c: &mut Criterion, name: &str, path: &std::path::Path) {
    let fmu = Fmu::load(path).unwrap();
    slave_loop(c, name, &mut fmu.instantiate("bench", false).unwrap());
}

/// set 6 inputs, doStep, get every output, on `s`
fn slave_loop(c: &mut Criterion, name: &str, s: &mut dyn Slave) {
    let inputs: Vec<u32> = INPUTS.iter().map(|n| s.vr(n).unwrap()).collect();
    let outputs: Vec<u32> = s
        .variables()
        .iter()
        .filter(|v| v.causality == Causality::Output && v.kind == Kind::Real)
        .map(|v| v.vr)
        .collect();
    s.setup(0.0, None).unwrap();
    s.exit_init().unwrap();
    let mut k = 0u64;
    let mut y = vec![0.0; outputs.len()];
    c.bench_function(name, |b| {
        b.iter(|| {
            s.set_reals(&inputs, &torques(k)).unwrap();
            s.do_step(k as f64 * H, H).unwrap();
            s.get_reals_into(&outputs, &mut y).unwrap();
            black_box(&y);
            k += 1;
        })
    });
}

fn c_abi(c: &mut Criterion) {
    let path = fmu_path();
    assert!(
        path.exists(),
        "{} is missing: run `cargo run --release -p nhwmm-tools -- package` first",
        path.display()
    );
    // doStep alone, inputs left at their start values (0)
    let fmu = Fmu::load(&path).unwrap();
    let mut s = fmu.instantiate("bench", false).unwrap();
    s.setup(0.0, None).unwrap();
    s.exit_init().unwrap();
    let mut k = 0u64;
    c.bench_function("c_abi/do_step", |b| {
        b.iter(|| {
            s.do_step(k as f64 * H, H).unwrap();
            k += 1;
        })
    });
    drop(s);
    master_loop(c, "c_abi/set6_do_step_get20", &path);
    let floor = floor_path();
    if floor.exists() {
        master_loop(c, "c_abi_floor/set6_do_step_get20", &floor);
    } else {
        eprintln!(
            "skipping c_abi_floor: {} is missing (cargo run --release -p nhwmm-tools -- package --fmu NhwmmFloor --out target/bench-fmus)",
            floor.display()
        );
    }
}

fn model(c: &mut Criterion) {
    let mut local = LocalSlave::<Plant>::new("bench").unwrap();
    slave_loop(c, "local/set6_do_step_get20", &mut local);
    model_loop::<Plant>(c, "model/do_step");
}

/// `M::do_step` with the plant's inputs set, in process
fn model_loop<M: Model>(c: &mut Criterion, name: &str) {
    let info = M::model_info();
    let mut values = Values::from_starts(&info);
    let log = Logger::silent();
    let mut plant = M::configure(&mut values, 0.0, &log).unwrap();
    let inputs = [
        VAR.inputs.tau_R,
        VAR.inputs.tau_L,
        VAR.inputs.tau_1,
        VAR.inputs.tau_2,
        VAR.inputs.F_x,
        VAR.inputs.F_y,
    ];
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            for (v, x) in inputs.iter().zip(torques(k)) {
                values.set_real(*v, x);
            }
            plant.do_step(&mut values, k as f64 * H, H, &log).unwrap();
            black_box(values.real(VAR.outputs.x_c));
            k += 1;
        })
    });
}

fn contact(c: &mut Criterion) {
    let path = Workspace::discover(&default_manifest())
        .expect("cargo metadata")
        .dist_fmu("NhwmmContactPlant");
    if path.exists() {
        master_loop(c, "contact/c_abi/set6_do_step_get26", &path);
    } else {
        eprintln!("skipping contact/c_abi: {} is missing", path.display());
    }
    model_loop::<ContactPlant>(c, "contact/model/do_step");
}

criterion_group!(benches, c_abi, model, contact);
criterion_main!(benches);
