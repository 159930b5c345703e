//! Hardware execution on loopback: NhwmmController -> NhwmmGateway (mode 1, real
//! time) -> TCP -> the board emulator process, which integrates its own robot
//! (case-1 initial state) on the wall clock. Its own test binary, so that no other
//! test of this crate competes for the 2 cores while it keeps its 1 ms slots.
//!
//! Bounded: the run (20 s of simulated = wall-clock time) happens on a worker thread;
//! if it has not finished within 90 s the emulator is killed (which fails the
//! gateway's next step at once) and the test fails. The emulator is killed and
//! reaped when its guard drops, on every path.

use nhwmm_tools::board_emulator::BoardEmulator;
use nhwmm_tools::coupling::Boards;
use nhwmm_tools::master::{self, FmuPaths};
use nhwmm_tools::metrics::{Metrics, Signals};
use nhwmm_tools::scenario::{Case, NullSpace, Sensing, Variant};
use nhwmm_tools::workspace::{default_manifest, Workspace};
use std::path::PathBuf;
use std::time::Duration;

fn workspace() -> Workspace {
    Workspace::discover(&default_manifest()).unwrap()
}

fn fmus() -> FmuPaths {
    FmuPaths {
        dist: std::env::var_os("NHWMM_DIST")
            .map(PathBuf::from)
            .unwrap_or_else(|| workspace().root.join("dist")),
    }
}

fn metrics(run: &master::Run) -> Metrics {
    Metrics::of(&Signals::from_table(&run.table).unwrap(), None)
}

/// Case 1, dynamic null space, 20 s in real time. The only errors known are the
/// controller's estimates (there is no plant FMU), so they are compared with the
/// emulated-boards run's estimates. Measured on the project's machine: estimated
/// end-effector RMS after 2 s 2.4e-4 to 3.6e-4 m over the link against 2.2e-5 m with
/// the emulated boards (the emulator's physics clock is not phase-locked to the
/// gateway's pacing, so some steps see zero or two physics ticks:
/// docs/results.md 6.6); look-ahead at 20 s 0.8e-3 to 3.5e-3 m from 0.05 m. Bounds:
/// end-effector 1.5e-3 m (over 4x the worst seen, 1 % of the initial error), the
/// look-ahead error at 20 s below a fifth of its initial value.
#[test]
fn case_1_over_the_link_tracks_like_the_emulated_boards() {
    let ws = workspace();
    let binary = ws.target_dir.join("release/nhwmm-board-emulator");
    let case = Case::of(1).unwrap();
    let mut linked =
        Variant::new(case, NullSpace::Dynamic, Boards::Link, Sensing::Encoders).unwrap();
    let emulated = Variant::new(
        case,
        NullSpace::Dynamic,
        Boards::Emulated,
        Sensing::Encoders,
    )
    .unwrap();
    let reference = metrics(&master::run(&emulated, &fmus()).unwrap());

    // case 1: no disturbance pulse
    let emulator =
        BoardEmulator::start(&binary, &case.pose, None, Duration::from_secs(10)).unwrap();
    let pid = emulator.id();
    linked.link = Some(emulator.addr.clone());
    let (tx, rx) = std::sync::mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = tx.send(master::run(&linked, &fmus()));
    });
    let result = rx.recv_timeout(Duration::from_secs(90));
    drop(emulator); // kills and reaps it, also when the run hung
    let run = match result {
        Ok(r) => r.unwrap(),
        Err(e) => panic!("the link run did not finish within 90 s ({e}); emulator killed"),
    };
    worker.join().unwrap();
    assert!(
        !std::path::Path::new(&format!("/proc/{pid}")).exists(),
        "the emulator process {pid} is still there"
    );

    let m = metrics(&run);
    assert_eq!(m.tracking.source, "estimate");
    let (l, e) = (&m.tracking, &reference.tracking_estimated);
    let overruns = run.table.column("NhwmmGateway.overruns").unwrap();
    eprintln!(
        "case 1 dynamic, link vs emulated boards (controller estimates): end-effector RMS after 2 s {:.3e} vs {:.3e} m, \
         max {:.3e} vs {:.3e} m; look-ahead at 20 s {:.3e} vs {:.3e} m; {} overruns; stepping {:.2} s",
        l.ee_rms_after_transient,
        e.ee_rms_after_transient,
        l.ee_max_after_transient,
        e.ee_max_after_transient,
        l.la_final,
        e.la_final,
        overruns.last().unwrap(),
        run.timing.stepping_s
    );
    assert!(run.timing.stepping_s >= 19.9, "paced to the wall clock");
    // A machine that stalls the master for tens of ms (overruns) lets the emulator's
    // robot run on under held torques: then only "still tracks" (4.5 % of the
    // initial 0.11 m error) is asserted, not the real-time bound.
    let missed = *overruns.last().unwrap();
    let bound = if missed <= 100.0 { 1.5e-3 } else { 5e-3 };
    if missed > 100.0 {
        eprintln!("{missed} overruns (> 0.5 % of the steps): the machine did not keep real time; bound {bound} m");
    }
    assert!(
        l.ee_rms_after_transient < bound,
        "{} (bound {bound} m, {missed} overruns)",
        l.ee_rms_after_transient
    );
    assert!(l.la_final < 0.2 * l.la_initial, "{}", l.la_final);
}
