//! Time of one 1 ms sample (`fmi2DoStep`) of NhwmmController.
//!
//! The inputs are replayed from a recorded case-1 co-simulation (the Gauss-Seidel
//! master, ideal boards), so every sample sees a real, moving measurement; time keeps
//! advancing past the recording (the case trajectories are defined for all t) and
//! the recording is replayed from its start (ideal sensing: a jump of the inputs
//! costs nothing extra).
//!
//! - `c_abi/<law>/set11_do_step_get15`: through the packaged `dist/NhwmmController.fmu`
//!   (rust-fmi, C ABI): set the 11 sensor inputs, `fmi2DoStep`, get the 15 Real
//!   outputs, as the master does; `<law>` = kinematic, dynamic.
//! - `c_abi/<law>/do_step`: `fmi2DoStep` alone (the target), the inputs held
//!   at one recorded sample (ideal sensing: the law's work does not depend on
//!   whether they move).
//! - `model/dynamic/do_step`: `nhwmm_controller`'s model through the `fmi_layer::Model`
//!   trait, in process: what the control law costs without the C ABI.
//!
//! Run with `cargo bench -p nhwmm-tools --bench controller_step` after
//! `nhwmm package` (`tools/bench.sh criterion` does both).

use criterion::{criterion_group, criterion_main, Criterion};
use fmi_layer::{Logger, Model, Values};
use nhwmm_controller::fmu::ControllerFmu;
use nhwmm_controller::variables::VAR;
use nhwmm_tools::coupling::{Boards, Plant, Role, ANGLES, IDEAL_SENSORS};
use nhwmm_tools::fmu::{Causality, Fmu, Kind, Value};
use nhwmm_tools::master::{self, FmuPaths};
use nhwmm_tools::scenario::{Case, NullSpace, Sensing, Variant};
use nhwmm_tools::workspace::{default_manifest, Workspace};
use std::hint::black_box;

const H: f64 = 1e-3;

fn sensors() -> Vec<&'static str> {
    ANGLES.iter().chain(&IDEAL_SENSORS).copied().collect()
}

/// The controller's 11 inputs at every row of a case-1 run (5 s).
fn recorded_inputs(paths: &FmuPaths) -> Vec<[f64; 11]> {
    let case = Case::of(1).unwrap();
    let v = Variant {
        stop: 5.0,
        ..Variant::new(case, NullSpace::Dynamic, Boards::Ideal, Sensing::Ideal).unwrap()
    };
    let run = master::run(&v, paths).unwrap();
    let cols: Vec<usize> = sensors()
        .iter()
        .map(|n| run.table.col(&format!("NhwmmController.{n}")).unwrap())
        .collect();
    run.table
        .rows
        .iter()
        .map(|r| std::array::from_fn(|i| r[cols[i]]))
        .collect()
}

fn c_abi(c: &mut Criterion) {
    let ws = Workspace::discover(&default_manifest()).expect("cargo metadata");
    let paths = FmuPaths {
        dist: std::env::var_os("NHWMM_DIST")
            .map(Into::into)
            .unwrap_or_else(|| ws.root.join("dist")),
    };
    let inputs = recorded_inputs(&paths);
    let fmu = Fmu::load(paths.path(Role::Controller.id(Plant::Ideal))).unwrap();
    let in_vrs = fmu.vrs(&sensors()).unwrap();
    let out_vrs: Vec<u32> = fmu
        .with_causality(Causality::Output)
        .filter(|v| v.kind == Kind::Real)
        .map(|v| v.vr)
        .collect();
    for ns in [NullSpace::Kinematic, NullSpace::Dynamic] {
        let mut s = fmu.instantiate("bench", false).unwrap();
        s.setup(0.0, None).unwrap();
        for (n, x) in [
            ("null_space", ns.index()),
            ("pose_source", 1),
            ("rate_source", 1),
        ] {
            s.set(n, &Value::Integer(x)).unwrap();
        }
        s.set_reals(&in_vrs, &inputs[0]).unwrap();
        s.exit_init().unwrap();
        let mut y = vec![0.0; out_vrs.len()];
        let mut k = 0usize;
        let name = format!("c_abi/{}/set11_do_step_get{}", ns.name(), out_vrs.len());
        c.bench_function(&name, |b| {
            b.iter(|| {
                s.set_reals(&in_vrs, &inputs[k % inputs.len()]).unwrap();
                s.do_step(k as f64 * H, H).unwrap();
                s.get_reals_into(&out_vrs, &mut y).unwrap();
                black_box(&y);
                k += 1;
            })
        });
        // fmi2DoStep alone, continuing the same instance's time
        let name = format!("c_abi/{}/do_step", ns.name());
        c.bench_function(&name, |b| {
            b.iter(|| {
                s.do_step(k as f64 * H, H).unwrap();
                k += 1;
            })
        });
    }

    // the same law in process, through the Model trait
    let info = <ControllerFmu as Model>::model_info();
    let mut values = Values::from_starts(&info);
    values.set_integer(VAR.config.pose_source.code(), 1);
    values.set_integer(VAR.config.rate_source.code(), 1);
    let vars = [
        VAR.inputs.theta_R,
        VAR.inputs.theta_L,
        VAR.inputs.q_1,
        VAR.inputs.q_2,
        VAR.inputs.dtheta_R,
        VAR.inputs.dtheta_L,
        VAR.inputs.dq_1,
        VAR.inputs.dq_2,
        VAR.inputs.x_c,
        VAR.inputs.y_c,
        VAR.inputs.phi,
    ];
    for (v, x) in vars.iter().zip(inputs[0]) {
        values.set_real(*v, x);
    }
    let log = Logger::silent();
    let mut model = ControllerFmu::configure(&mut values, 0.0, &log).unwrap();
    let mut k = 0usize;
    c.bench_function("model/dynamic/do_step", |b| {
        b.iter(|| {
            for (v, x) in vars.iter().zip(inputs[k % inputs.len()]) {
                values.set_real(*v, x);
            }
            model.do_step(&mut values, k as f64 * H, H, &log).unwrap();
            black_box(values.real(VAR.outputs.tau_R));
            k += 1;
        })
    });
}

criterion_group!(benches, c_abi);
criterion_main!(benches);
