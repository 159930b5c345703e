//! Couples a controller FMU of your own to the NH-WMM plant FMU and writes what
//! happened as CSV. The controller must have Real inputs `theta_R`, `theta_L`,
//! `q_1`, `q_2` (rad: the wheel and joint encoder angles) and Real outputs `tau_R`,
//! `tau_L`, `tau_1`, `tau_2` (N.m); the connections refuse anything else. Try it
//! with the project's own controller:
//!
//! `cargo run --release -p nhwmm-cosim --example couple -- dist/NhwmmPlant.fmu dist/NhwmmController.fmu out.csv`

use nhwmm_cosim::{fmu::Fmu, Algorithm, Master, Recorder, System, Timing, Value};
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [plant, controller, csv] = args.as_slice() else {
        return Err("usage: couple PLANT.fmu CONTROLLER.fmu OUT.csv".into());
    };
    // the application's logger: the FMUs' warnings and errors reach stderr, and
    // refused calls say why
    nhwmm_cosim::log::Logger::new(log::LevelFilter::Warn).install()?;

    let mut system = System::new();
    // step order = the order added: the controller samples the plant at t_k,
    // then the plant integrates [t_k, t_k+1) under the torques it computed
    let ctrl = Fmu::load(controller)?.instantiate("MyController", false)?;
    let ctrl = system.add(Box::new(ctrl), Timing::Sampled)?;
    let robot = Fmu::load(plant)?.instantiate("NhwmmPlant", false)?;
    let robot = system.add(Box::new(robot), Timing::Continuous)?;
    for angle in ["theta_R", "theta_L", "q_1", "q_2"] {
        system.connect(robot, angle, ctrl, angle)?;
    }
    for torque in ["tau_R", "tau_L", "tau_1", "tau_2"] {
        system.connect(ctrl, torque, robot, torque)?;
    }
    // a start value of the plant (a heavier chassis)
    system.set_start(robot, "m_c", Value::Real(20.0))?;

    let record = Recorder::select(&["NhwmmPlant.x_e", "NhwmmPlant.y_e", "MyController.tau_R"]);
    let mut master = Master::new(system, Algorithm::GaussSeidel, 1e-3, 2.0, record)?;
    master.initialize()?;
    master.run()?;
    let (_, recording) = master.terminate()?;

    let mut out = std::io::BufWriter::new(std::fs::File::create(csv)?);
    writeln!(out, "{}", recording.columns().join(","))?;
    for row in recording.rows() {
        let cells: Vec<String> = row.iter().map(f64::to_string).collect();
        writeln!(out, "{}", cells.join(","))?;
    }
    println!("{} rows written to {csv}", recording.len());
    Ok(())
}
