//! `nhwmm run` as a user types it (the binary, on the packaged `dist/*.fmu` or
//! `$NHWMM_DIST`): a stop time too long to record is refused up front with what it
//! would need; `--no-output` records nothing, so a run of 1e9 s starts in a few MB
//! (started, measured and stopped here: it would take days); negative numbers reach
//! the validation; the gateway's mode is refused as `--set`; the command runs outside
//! a checkout; `--link` runs against an emulator started beforehand, and a second
//! session starts like the first.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn dist() -> PathBuf {
    nhwmm_test_support::packaged_dist(&["NhwmmController", "NhwmmPlant", "NhwmmGateway"])
}

fn nhwmm(args: &[&str], cwd: Option<&Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_nhwmm"));
    c.args(args).env_remove("NHWMM_WORKSPACE");
    if let Some(d) = cwd {
        c.current_dir(d);
    }
    c.output().expect("nhwmm runs")
}

/// `nhwmm run --case 1 ARGS --dist <the packaged FMUs>`.
fn case1(args: &[&str]) -> Output {
    let dist = dist();
    let mut all = vec!["run", "--case", "1"];
    all.extend_from_slice(args);
    all.extend(["--dist", dist.to_str().unwrap()]);
    nhwmm(&all, None)
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `VmHWM` (peak resident memory) of process `pid` [kB], if it still runs.
fn peak_rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// `nhwmm run --case 1 --null-space dynamic --no-output --stop STOP`, started.
fn no_output_run(stop: &str) -> std::process::Child {
    let dist = dist();
    Command::new(env!("CARGO_BIN_EXE_nhwmm"))
        .args([
            "run",
            "--case",
            "1",
            "--null-space",
            "dynamic",
            "--no-output",
        ])
        .args(["--stop", stop, "--dist", dist.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Far below what the recording of case 1 (57 columns) would take at 1 ms for 600 s
/// (274 MB, and as much again for its copy as a table).
const NO_RECORDING_KB: u64 = 50_000;

#[test]
fn a_stop_time_too_long_to_record_is_refused_before_it_starts() {
    let started = Instant::now();
    let r = case1(&["--stop", "1e9"]);
    let (out, err) = text(&r);
    assert_eq!(r.status.code(), Some(1), "{out}\n{err}");
    // 1e12 steps + 1 rows x 57 columns x 8 bytes
    assert!(
        err.contains(
            "the recording of 1000000000001 rows x 57 columns would need 456 TB of memory"
        ),
        "{err}"
    );
    assert!(err.contains("--no-output"), "{err}");
    assert!(!err.contains("memory allocation"), "{err}");
    // refused up front, not after stepping
    assert!(started.elapsed() < Duration::from_secs(60));
    assert!(out.is_empty(), "{out}");
}

#[test]
fn no_output_records_nothing_so_memory_does_not_grow_with_the_stop_time() {
    let mut child = no_output_run("1e9");
    // give it time to load, initialize and step for a while (about 1 us a step)
    std::thread::sleep(Duration::from_secs(4));
    let running = child.try_wait().unwrap().is_none();
    let peak = peak_rss_kb(child.id());
    let _ = child.kill();
    let out = child.wait_with_output().unwrap();
    assert!(
        running,
        "the run ended early ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let peak = peak.expect("VmHWM of the running process");
    eprintln!("nhwmm run --stop 1e9 --no-output: peak resident memory {peak} kB after 4 s");
    // the recording of 1e12 steps would be 456 TB; nothing but the FMUs and the master
    assert!(peak < NO_RECORDING_KB, "{peak} kB");
}

#[test]
fn no_output_over_600_s_records_nothing() {
    // the measurement of the issue: a 600 s run with --no-output used 560 MB
    let mut child = no_output_run("600");
    // the peak, sampled until the process exits (its status file goes then)
    let mut peak = 0;
    while child.try_wait().unwrap().is_none() {
        peak = peak_rss_kb(child.id()).unwrap_or(peak);
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    eprintln!("nhwmm run --stop 600 --no-output: peak resident memory {peak} kB");
    assert!(stdout.contains("600000 steps"), "{stdout}");
    // nothing printed but the timing, no file written
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    assert!(peak > 0 && peak < NO_RECORDING_KB, "{peak} kB");
}

#[test]
fn negative_numbers_reach_the_validation() {
    let r = case1(&["--step", "-0.001"]);
    let (_, err) = text(&r);
    assert!(!r.status.success());
    assert!(
        err.contains("the step -0.001 s must be a positive number of seconds"),
        "{err}"
    );
    let r = nhwmm(
        &["simulate-plant", "--stop", "-1", "--fmu", "none.fmu"],
        None,
    );
    let (_, err) = text(&r);
    assert!(!err.contains("unexpected argument"), "{err}");
}

#[test]
fn the_gateway_mode_is_refused_as_a_start_value() {
    let r = case1(&[
        "--boards",
        "emulated",
        "--set",
        "NhwmmGateway.mode=1",
        "--no-output",
    ]);
    let (out, err) = text(&r);
    assert_eq!(r.status.code(), Some(1), "{out}");
    assert!(
        err.contains("the gateway's mode is set by --boards"),
        "{err}"
    );
    assert!(out.is_empty(), "{out}");
}

#[test]
fn run_works_outside_a_checkout_and_a_short_run_has_no_window_after_the_transient() {
    let dist = dist().canonicalize().unwrap();
    let away = tempfile::tempdir().unwrap();
    let out = away.path().join("out");
    let r = nhwmm(
        &[
            "run",
            "--case",
            "1",
            "--null-space",
            "dynamic",
            "--stop",
            "0.5",
            "--dist",
            dist.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        Some(away.path()),
    );
    let (stdout, err) = text(&r);
    assert!(r.status.success(), "{stdout}\n{err}");
    assert!(
        stdout.contains("the run ends before 2 s: no error after the transient"),
        "{stdout}"
    );
    assert!(!stdout.contains("RMS 0.000e0"), "{stdout}");
    for f in [
        "dynamic-stop0.5.csv",
        "metrics-dynamic-stop0.5.json",
        "case1-dynamic-stop0.5.png",
        "dynamic-stop0.5.gif",
    ] {
        assert!(out.join(f).is_file(), "{f}: {stdout}");
    }
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("metrics-dynamic-stop0.5.json")).unwrap(),
    )
    .unwrap();
    let t = &json["dynamic-stop0.5"]["tracking"];
    assert!(t["ee_rms_after_transient"].is_null(), "{json}");
    assert!(t["ee_initial"].as_f64().unwrap() > 0.1);
    // without --dist it needs a checkout, and says so
    let r = nhwmm(&["run", "--case", "1", "--no-output"], Some(away.path()));
    assert!(
        text(&r).1.contains("no Cargo.toml with [workspace]"),
        "{}",
        text(&r).1
    );
}

/// An emulator started by hand, at case 1's pose: two runs against it with
/// `--link` record the same controller outputs, bit for bit (each session starts
/// from the emulator's initial state), and no output file name holds a ':'.
#[test]
fn link_runs_against_an_emulator_started_beforehand() {
    let dist = dist();
    let emulator = Path::new(env!("CARGO_BIN_EXE_nhwmm"))
        .parent()
        .unwrap()
        .join("nhwmm-board-emulator");
    assert!(
        emulator.is_file(),
        "{} is missing: cargo build --release -p nhwmm-board-emulator",
        emulator.display()
    );
    let mut emu = Command::new(&emulator)
        .args(["--tcp", "127.0.0.1:0", "--rt-priority", "0"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    struct Kill(std::process::Child);
    impl Drop for Kill {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let stdout = emu.stdout.take().unwrap();
    let emu = Kill(emu);
    let mut addr = String::new();
    for l in BufReader::new(stdout).lines() {
        let l = l.unwrap();
        if let Some(a) = l.strip_prefix("tcp ") {
            addr = a.trim().to_owned();
        }
        if l.trim() == "ready" {
            break;
        }
    }
    assert!(!addr.is_empty());
    let out = tempfile::tempdir().unwrap();
    let run = |dir: &str| {
        let o = out.path().join(dir);
        let r = nhwmm(
            &[
                "run",
                "--case",
                "1",
                "--null-space",
                "dynamic",
                "--boards",
                "link",
                "--link",
                &addr,
                "--stop",
                "0.3",
                "--dist",
                dist.to_str().unwrap(),
                "--out",
                o.to_str().unwrap(),
            ],
            None,
        );
        let (stdout, err) = text(&r);
        assert!(r.status.success(), "{stdout}\n{err}");
        let names: Vec<String> = std::fs::read_dir(&o)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.contains(':')), "{names:?}");
        let (t, _) =
            nhwmm_tools::table::Table::read_csv(&o.join("dynamic-link-stop0.3.csv")).unwrap();
        let cols: Vec<usize> = (0..t.columns.len())
            .filter(|&j| t.columns[j].starts_with("NhwmmController."))
            .collect();
        t.rows
            .iter()
            .map(|r| cols.iter().map(|&j| r[j].to_bits()).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    let first = run("first");
    let second = run("second");
    assert_eq!(first.len(), 301);
    assert!(
        first == second,
        "the second session did not start like the first"
    );
    drop(emu);
}
