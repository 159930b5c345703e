//! Hardware execution on loopback: NhwmmController -> NhwmmGateway (mode 1) -> TCP ->
//! the board emulator process, which integrates its own robot. Its physics is
//! triggered by the gateway's commands (one tick per new PWM frame), so a link run
//! does not depend on scheduling: paced or not, loaded machine or not, it computes
//! the same numbers, and they are those of the emulated-boards co-simulation without
//! the encoder delay (the same physics, sampled at the same instants). Its own test
//! binary, so that no other test of this crate competes for the 2 cores.
//!
//! Bounded: each run happens on a worker thread; if it has not finished within
//! 120 s the emulator is killed (which fails the gateway's next step at once) and the
//! test fails. The emulator is killed and reaped when its guard drops, on every path.

use nhwmm_tools::board_emulator::BoardEmulator;
use nhwmm_tools::coupling::{Boards, Role};
use nhwmm_tools::master::{self, FmuPaths, Run};
use nhwmm_tools::scenario::{Case, NullSpace, Sensing, Variant};
use nhwmm_tools::workspace::{default_manifest, Workspace};
use std::time::Duration;

fn workspace() -> Workspace {
    Workspace::discover(&default_manifest()).unwrap()
}

fn fmus() -> FmuPaths {
    FmuPaths {
        dist: nhwmm_test_support::packaged_dist(&[]),
    }
}

fn variant(case: i32, boards: Boards, stop: f64) -> Variant {
    let mut v = Variant::new(
        Case::of(case).unwrap(),
        NullSpace::Dynamic,
        boards,
        Sensing::Encoders,
    )
    .unwrap();
    v.stop = stop;
    v
}

fn set(v: &mut Variant, role: Role, name: &str, value: &str) {
    v.overrides.push((role, name.into(), value.into()));
}

/// Runs `v` over the link against a fresh board emulator (with the variant's pulse).
fn link_run(v: &Variant) -> Run {
    let binary = workspace().target_dir.join("release/nhwmm-board-emulator");
    let emulator = BoardEmulator::start_stepped(
        &binary,
        v.case.pose(),
        v.pulse().as_ref(),
        v.step,
        Duration::from_secs(10),
    )
    .unwrap();
    let pid = emulator.id();
    let mut linked = v.clone();
    linked.link = Some(emulator.addr.clone());
    let (tx, rx) = std::sync::mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = tx.send(master::run(&linked, &fmus()));
    });
    let result = rx.recv_timeout(Duration::from_secs(120));
    drop(emulator); // kills and reaps it, also when the run hung
    let run = match result {
        Ok(r) => r.unwrap(),
        Err(e) => panic!("the link run did not finish within 120 s ({e}); emulator killed"),
    };
    worker.join().unwrap();
    assert!(
        !std::path::Path::new(&format!("/proc/{pid}")).exists(),
        "the emulator process {pid} is still there"
    );
    run
}

/// The controller's outputs (every `NhwmmController.*` column), by name.
fn controller_columns(run: &Run) -> Vec<(String, Vec<f64>)> {
    let cols: Vec<(String, Vec<f64>)> = run
        .table
        .columns
        .iter()
        .filter(|c| c.starts_with("NhwmmController."))
        .map(|c| (c.clone(), run.table.column(c).unwrap()))
        .collect();
    assert!(cols.len() >= 8, "{:?}", run.table.columns);
    cols
}

/// `a` and `b` hold bit for bit the same controller outputs, on the same rows.
fn assert_same_controller_outputs(a: &Run, b: &Run, what: &str) {
    let (ca, cb) = (controller_columns(a), controller_columns(b));
    assert_eq!(ca.len(), cb.len(), "{what}: the columns");
    for ((name, x), (name_b, y)) in ca.iter().zip(&cb) {
        assert_eq!(name, name_b);
        assert_eq!(x.len(), y.len(), "{what}: {name} rows");
        if let Some(k) = (0..x.len()).find(|&k| x[k].to_bits() != y[k].to_bits()) {
            panic!(
                "{what}: {name} differs first at row {k} (t = {}): {} vs {}",
                a.table.column("time").map_or(f64::NAN, |t| t[k]),
                x[k],
                y[k]
            );
        }
    }
}

/// Case 1 over the link, 2 s: paced to the wall clock (with whatever overruns the
/// machine causes) and as fast as the master goes, the controller computes the same
/// numbers, bit for bit, and they are the emulated-boards co-simulation's without
/// the encoder delay (whose physics is the plant FMU's, sampled at the same steps).
#[test]
fn link_runs_do_not_depend_on_scheduling_and_equal_the_emulated_boards() {
    let paced = variant(1, Boards::Link, 2.0);
    let mut unpaced = paced.clone();
    set(&mut unpaced, Role::Gateway, "real_time", "false");
    let a = link_run(&paced);
    let b = link_run(&unpaced);
    let overruns = a.table.column("NhwmmGateway.overruns").unwrap();
    eprintln!(
        "case 1 over the link, 2 s: paced {:.2} s ({} overruns), unpaced {:.2} s",
        a.timing.stepping_s,
        overruns.last().unwrap(),
        b.timing.stepping_s
    );
    assert!(a.timing.stepping_s >= 1.99, "paced to the wall clock");
    assert_same_controller_outputs(&a, &b, "paced vs unpaced link runs");

    let mut emulated = variant(1, Boards::Emulated, 2.0);
    set(&mut emulated, Role::Gateway, "encoder_delay", "0");
    let e = master::run(&emulated, &fmus()).unwrap();
    assert_same_controller_outputs(&a, &e, "link vs emulated boards (encoder_delay = 0)");
    for c in ["count_R", "count_L", "count_1", "count_2"] {
        let name = format!("NhwmmGateway.{c}");
        assert_eq!(
            a.table.column(&name).unwrap(),
            e.table.column(&name).unwrap(),
            "{name}"
        );
    }
}

/// At a 5 ms step the emulator's physics ticks 5 ms per command (`--rate 200`): the
/// link run (unpaced) is still the emulated boards' without the encoder delay, at
/// the same step, bit for bit.
#[test]
fn a_link_run_at_a_5_ms_step_equals_the_emulated_boards_at_it() {
    let mut linked = variant(1, Boards::Link, 2.0).with_step(0.005).unwrap();
    set(&mut linked, Role::Gateway, "real_time", "false");
    let a = link_run(&linked);
    assert_eq!(a.table.rows.len(), 401);
    let mut emulated = variant(1, Boards::Emulated, 2.0).with_step(0.005).unwrap();
    set(&mut emulated, Role::Gateway, "encoder_delay", "0");
    let e = master::run(&emulated, &fmus()).unwrap();
    assert_same_controller_outputs(&a, &e, "link vs emulated boards at 5 ms");
}

/// Case 2 over the link (unpaced, to just past the pulse): the emulator's robot takes
/// the pulse, at the same steps as the plant does in the emulated-boards run.
#[test]
fn case_2_over_the_link_takes_the_pulse_like_the_plant() {
    let stop = 6.0;
    let mut linked = variant(2, Boards::Link, stop);
    set(&mut linked, Role::Gateway, "real_time", "false");
    let disturbed = link_run(&linked);
    let undisturbed = link_run(&linked.without_disturbance());
    let t = disturbed.table.column("time").unwrap();
    let tau = disturbed.table.column("NhwmmController.tau_1").unwrap();
    let tau0 = undisturbed.table.column("NhwmmController.tau_1").unwrap();
    let first = (0..t.len()).find(|&k| tau[k] != tau0[k]);
    let pulse = linked.case.disturbance().unwrap();
    // the pulse acts over [t_dist, t_dist + T_dist): nothing changes before
    let first = first.expect("the pulse changed nothing");
    assert!(
        t[first] > pulse.t,
        "changed at t = {} before the pulse",
        t[first]
    );
    eprintln!(
        "case 2 over the link: the controller's output first differs at t = {}",
        t[first]
    );

    let mut emulated = variant(2, Boards::Emulated, stop);
    set(&mut emulated, Role::Gateway, "encoder_delay", "0");
    let e = master::run(&emulated, &fmus()).unwrap();
    assert_same_controller_outputs(&disturbed, &e, "case 2: link vs emulated boards");
}
