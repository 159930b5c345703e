//! NhwmmGateway driven through its C ABI (the built release .so): the emulated
//! boards, the FMU state in both modes (link mode refuses it), link-mode failures
//! (a lost board, a peer streaming garbage) reported as fmi2Error
//! with their message logged. Link mode uses the release `nhwmm-board-emulator`
//! next to the library (`cargo build --release -p hw-gateway -p nhwmm-board-emulator` builds both).

use fmi_layer::ffi::*;
use nhwmm_tests::{lib_dir, Api, Description, Instance};
use std::ffi::CString;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;

const OK: fmi2Status = Status::Ok as fmi2Status;
const ERROR: fmi2Status = Status::Error as fmi2Status;
const WARNING: fmi2Status = Status::Warning as fmi2Status;

/// A paced step on a loaded machine may overrun its slot: it then logs a warning
/// and returns fmi2Warning, which is still a completed step.
fn completed(s: fmi2Status) -> bool {
    s == OK || s == WARNING
}

fn gateway() -> &'static (Api, Description) {
    static G: OnceLock<(Api, Description)> = OnceLock::new();
    G.get_or_init(|| {
        let api = Api::load("NhwmmGateway");
        let desc = Description::of(&api);
        (api, desc)
    })
}

fn set_int(i: &Instance, desc: &Description, name: &str, x: i32) {
    let vr = desc.vr(name);
    assert_eq!(unsafe { (i.api.fmi2SetInteger)(i.c, &vr, 1, &x) }, OK);
}

fn set_bool(i: &Instance, desc: &Description, name: &str, x: bool) {
    let vr = desc.vr(name);
    let b = fmi2Boolean::from(x);
    assert_eq!(unsafe { (i.api.fmi2SetBoolean)(i.c, &vr, 1, &b) }, OK);
}

fn set_str(i: &Instance, desc: &Description, name: &str, x: &str) {
    let vr = desc.vr(name);
    let s = CString::new(x).unwrap();
    let p = s.as_ptr();
    assert_eq!(unsafe { (i.api.fmi2SetString)(i.c, &vr, 1, &p) }, OK);
}

fn get_int(i: &Instance, desc: &Description, name: &str) -> i32 {
    let vr = desc.vr(name);
    let mut x = 0;
    assert_eq!(unsafe { (i.api.fmi2GetInteger)(i.c, &vr, 1, &mut x) }, OK);
    x
}

fn real(i: &Instance, desc: &Description, name: &str) -> f64 {
    let (s, v) = i.get_real(&[desc.vr(name)]);
    assert_eq!(s, OK);
    v[0]
}

fn set_real(i: &Instance, desc: &Description, name: &str, x: f64) {
    assert_eq!(i.set_real(&[desc.vr(name)], &[x]), OK);
}

#[test]
fn emulated_boards_follow_the_spec_formulas_through_the_abi() {
    let (api, desc) = gateway();
    let i = Instance::new(api, desc, "gw");
    set_real(&i, desc, "tau_1_cmd", 3.0);
    set_real(&i, desc, "tau_R_cmd", -100.0); // beyond the limit: clipped
    set_real(&i, desc, "q_1", 1.0);
    set_int(&i, desc, "encoder_delay", 0);
    i.initialize();
    assert_eq!(i.step(0.0, 1e-3), OK, "{:?}", i.log.lines());
    let d = (1023.0f64 * 3.0 / (0.0302 * 66.0) / 5.0).round() as i32;
    assert_eq!(get_int(&i, desc, "duty_1"), d);
    assert_eq!(get_int(&i, desc, "duty_R"), -1023);
    assert!((real(&i, desc, "tau_R") + 0.0302 * 14.0 * 5.0).abs() < 1e-12);
    let tau_1 = 0.0302 * 66.0 * 5.0 * f64::from(d) / 1023.0;
    assert!((real(&i, desc, "tau_1") - tau_1).abs() < 1e-12);
    let n = (66.0 * 2000.0 / std::f64::consts::TAU).floor();
    assert_eq!(get_int(&i, desc, "count_1"), n as i32);
    let angle = n * std::f64::consts::TAU / (2000.0 * 66.0);
    assert!((real(&i, desc, "q_1_enc") - angle).abs() < 1e-12);
    assert_eq!(get_int(&i, desc, "overruns"), 0);
    assert_eq!(get_int(&i, desc, "frame_errors"), 0);
}

#[test]
fn emulated_fmu_state_restores_the_encoder_delay_line() {
    let (api, desc) = gateway();
    let i = Instance::new(api, desc, "gw");
    set_int(&i, desc, "encoder_delay", 2);
    i.initialize();
    let run = |from: usize, to: usize| -> Vec<i32> {
        (from..to)
            .map(|k| {
                set_real(&i, desc, "theta_L", 0.001 * (k * k) as f64);
                assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
                get_int(&i, desc, "count_L")
            })
            .collect()
    };
    run(0, 5);
    let saved = i.serialize();
    let first = run(5, 10);
    assert_eq!(i.deserialize(&saved), OK, "{:?}", i.log.lines());
    let again = run(5, 10);
    assert_eq!(first, again);
}

struct Emulator(Child, String);

impl Emulator {
    fn start() -> Self {
        let path = lib_dir().join("nhwmm-board-emulator");
        assert!(
            path.exists(),
            "{} is missing: cargo build --release -p nhwmm-board-emulator",
            path.display()
        );
        let mut child = Command::new(path)
            .args(["--tcp", "127.0.0.1:0", "--exit-after", "30"])
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let mut addr = String::new();
        let out = BufReader::new(child.stdout.take().unwrap());
        for line in out.lines().map_while(Result::ok) {
            if let Some(a) = line.strip_prefix("tcp ") {
                addr = a.to_owned();
            }
            if line == "ready" {
                break;
            }
        }
        assert!(!addr.is_empty(), "the emulator printed no address");
        Self(child, addr)
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// fmi2GetFMUstate's status (the state, if any, is freed).
fn get_state_status(i: &Instance) -> fmi2Status {
    unsafe {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st = (i.api.fmi2GetFMUstate)(i.c, &mut s);
        if !s.is_null() {
            (i.api.fmi2FreeFMUstate)(i.c, &mut s);
        }
        st
    }
}

fn link_instance<'a>(api: &'a Api, desc: &Description, link: &str, name: &str) -> Instance<'a> {
    let i = Instance::new(api, desc, name);
    set_int(&i, desc, "mode", 1);
    set_str(&i, desc, "link", link);
    set_bool(&i, desc, "real_time", true);
    i
}

#[test]
fn link_mode_refuses_fmu_states_and_the_session_goes_on() {
    let (api, desc) = gateway();
    let emu = Emulator::start();
    let i = link_instance(api, desc, &emu.1, "gw");
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter(), OK);
    // read in initialization mode: a preview that opens no link (issue 7), so no
    // counts yet; after exit, the counts the boards hold (q_1 = 60 deg)
    assert_eq!(real(&i, desc, "q_1_enc"), 0.0);
    // before the link opens, a state holds no link: it can be saved
    let before_exit = i.serialize();
    assert_eq!(i.exit(), OK, "{:?}", i.log.lines());
    let per_count = std::f64::consts::TAU / (2000.0 * 66.0);
    let q1 = real(&i, desc, "q_1_enc");
    assert!((q1 - 60f64.to_radians()).abs() <= per_count + 1e-12, "{q1}");
    let run = |from: usize, to: usize| {
        for k in from..to {
            assert!(
                completed(i.step(k as f64 * 1e-3, 1e-3)),
                "{:?}",
                i.log.lines()
            );
        }
    };
    run(0, 20);
    assert!(real(&i, desc, "link_rtt") > 0.0);
    // fmi2GetFMUstate and fmi2SetFMUstate are refused, saying why ...
    i.log.clear();
    assert_eq!(get_state_status(&i), ERROR);
    assert!(
        i.log
            .has(&["fmi2GetFMUstate", "not supported in link mode", "fmi2Reset"]),
        "{:?}",
        i.log.lines()
    );
    i.log.clear();
    assert_eq!(i.deserialize(&before_exit), ERROR);
    assert!(
        i.log
            .has(&["fmi2SetFMUstate", "not supported in link mode"]),
        "{:?}",
        i.log.lines()
    );
    // ... and change nothing: the session goes on
    run(20, 40);
    // the state saved before the link opened restores into a new instance, which
    // then makes its own handshake (the emulator serves one connection at a time)
    drop(i);
    let j = Instance::new(api, desc, "restored");
    assert_eq!(j.deserialize(&before_exit), OK, "{:?}", j.log.lines());
    assert_eq!(j.exit(), OK, "{:?}", j.log.lines());
    assert!(completed(j.step(0.0, 1e-3)), "{:?}", j.log.lines());
    assert!(real(&j, desc, "link_rtt") > 0.0);
}

/// A peer that streams 'A' (never a frame delimiter) at whoever connects, until
/// they close or 20 s pass.
fn streaming_peer() -> (String, std::thread::JoinHandle<()>) {
    use std::io::Write;
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let t = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let end = std::time::Instant::now() + std::time::Duration::from_secs(20);
        while std::time::Instant::now() < end && s.write_all(&[b'A'; 4096]).is_ok() {}
    });
    (addr, t)
}

#[test]
fn link_mode_exit_initialization_holds_its_timeout_against_a_streaming_peer() {
    let (api, desc) = gateway();
    let (addr, peer) = streaming_peer();
    let i = link_instance(api, desc, &addr, "gw");
    set_real(&i, desc, "timeout", 0.2);
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter(), OK);
    let start = std::time::Instant::now();
    assert_eq!(i.exit(), ERROR);
    let took = start.elapsed();
    eprintln!("fmi2ExitInitializationMode against a peer streaming 'A': fmi2Error after {took:?}");
    // generous against a loaded machine; before the fix: 22 s to 121 s
    assert!(took.as_secs_f64() < 0.2 + 1.0, "{took:?}");
    assert!(
        i.log
            .has(&["fmi2ExitInitializationMode", "no valid answer"]),
        "{:?}",
        i.log.lines()
    );
    drop(i);
    peer.join().unwrap();
}

#[test]
fn link_mode_board_lost_mid_run_is_an_fmi2_error_with_its_reason() {
    let (api, desc) = gateway();
    let mut emu = Emulator::start();
    let i = Instance::new(api, desc, "gw");
    set_int(&i, desc, "mode", 1);
    set_str(&i, desc, "link", &emu.1);
    set_bool(&i, desc, "real_time", true);
    i.initialize();
    for k in 0..10 {
        assert!(
            completed(i.step(k as f64 * 1e-3, 1e-3)),
            "{:?}",
            i.log.lines()
        );
    }
    let _ = emu.0.kill();
    let _ = emu.0.wait();
    let start = std::time::Instant::now();
    assert_eq!(i.step(0.01, 1e-3), ERROR);
    assert!(start.elapsed().as_secs_f64() < 0.1 + 0.05);
    assert!(i.log.has(&["fmi2DoStep", "lost"]), "{:?}", i.log.lines());
}

#[test]
fn link_mode_unreachable_boards_fail_exit_initialization() {
    let (api, desc) = gateway();
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let i = Instance::new(api, desc, "gw");
    set_int(&i, desc, "mode", 1);
    set_str(&i, desc, "link", &format!("127.0.0.1:{port}"));
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.exit(), ERROR);
    assert!(
        i.log.has(&["cannot reach the boards"]),
        "{:?}",
        i.log.lines()
    );
}
