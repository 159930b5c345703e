//! The seeded random driver of `nhwmm_tests::fuzz` over FMI call sequences on the
//! built FMU binaries (issue 7, point 5; issue 20 for NhwmmContactPlant).
//!
//! Bounded by default (`CALLS` per FMU, a few seconds in release); for a longer
//! hunt: `NHWMM_FUZZ_CALLS=1000000 NHWMM_FUZZ_SEED=7 cargo test --release -p
//! nhwmm-tests --test fuzz_abi`.

use nhwmm_tests::fuzz::{fuzz, Target, CALLS};

fn target<'a>(id: &'a str, skip: &'a [&'a str], longest_h: f64) -> Target<'a> {
    Target {
        id,
        skip,
        longest_h,
        calls: CALLS,
        extreme: &[],
        short_steps: false,
    }
}

#[test]
fn fuzz_plant() {
    fuzz(&target("NhwmmPlant", &[], 0.5));
}

#[test]
fn fuzz_controller() {
    fuzz(&target("NhwmmController", &[], 1.0));
}

#[test]
fn fuzz_gateway() {
    fuzz(&target(
        "NhwmmGateway",
        &["mode", "link", "real_time", "frame_log"],
        0.01,
    ));
}

/// NhwmmContactPlant with huge geometry (set and forged into restored states) and
/// steps down to 1e-13 s, in a process of its own (`fuzz_child`) in an empty working
/// directory: the process survives, and MuJoCo wrote nothing to its standard error
/// or `MUJOCO_LOG.TXT` (its default log handler does both, and its default error
/// handler ends the process).
#[test]
fn fuzz_contact_plant_in_a_process_of_its_own() {
    let dir = std::env::temp_dir().join(format!("nhwmm-fuzz-contact-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let calls = std::env::var("NHWMM_FUZZ_CALLS").unwrap_or_else(|_| CALLS.to_string());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fuzz_child"))
        .args(["NhwmmContactPlant", &calls])
        .current_dir(&dir)
        .env("NHWMM_LIB_DIR", nhwmm_tests::lib_dir())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        out.status.success(),
        "the driver ended with {}: {stdout}\n{stderr}",
        out.status
    );
    println!("{stdout}");
    assert!(stderr.is_empty(), "standard error: {stderr}");
    assert!(files.is_empty(), "files written: {files:?}");
}
