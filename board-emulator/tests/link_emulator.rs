//! Link mode end to end on loopback: the gateway model against the board emulator
//! process (TCP and pty), with its physics replayed exactly from the reports; the
//! emulator killed and frozen mid-run; its watchdog; the frame log.

mod common;

use common::{link_values, Driver, EmulatorProcess};
use nhwmm_board_emulator::{encoder_angles, EmulatorConfig};
use nhwmm_boards::boards::JOINTS;
use nhwmm_boards::link::{Link, LinkConfig, LinkError};
use nhwmm_boards::protocol::status;
use nhwmm_boards::transport::Endpoint;
use nhwmm_boards::variables::VAR;
use nhwmm_robot::{Inputs, Integrator, State};
use std::time::{Duration, Instant};

/// The emulator's physics step in these tests: one Runge-Kutta step per 1 ms tick keeps
/// an unoptimized (test-profile) emulator real-time.
const MAX_SUBSTEP: f64 = 1e-3;

/// The emulator's physics, replayed from what its reports say: the duty codes
/// applied and the physics tick at which each report was sampled.
struct Replay {
    cfg: EmulatorConfig,
    state: State,
    tick: u32,
    offset: i32,
}

impl Replay {
    fn new(offset: i32, tick: u32) -> Self {
        let cfg = EmulatorConfig {
            max_substep: MAX_SUBSTEP,
            ..Default::default()
        };
        Self {
            state: cfg.initial,
            cfg,
            tick,
            offset,
        }
    }

    fn advance_to(&mut self, tick: u32, duties: [i16; JOINTS]) {
        let b = &self.cfg.boards;
        let tau: [f64; JOINTS] = std::array::from_fn(|j| b.torque_of_duty(j, i32::from(duties[j])));
        let inputs = Inputs {
            tau: tau.into(),
            ..Default::default()
        };
        while self.tick != tick {
            self.state = Integrator {
                max_substep: self.cfg.max_substep,
            }
            .step(&self.cfg.params, &self.state, &inputs, 1.0 / self.cfg.rate)
            .unwrap();
            self.tick = self.tick.wrapping_add(1);
        }
    }

    fn counts(&self) -> [i32; JOINTS] {
        let a = encoder_angles(&self.state);
        std::array::from_fn(|j| self.cfg.boards.count(j, a[j]).wrapping_add(self.offset))
    }
}

/// Steps `d` until the emulator's physics has advanced `ticks` ticks (1 ms each)
/// past the handshake (triggered: `ticks` steps; at most `5 ticks`), with `control` choosing the
/// torques from the encoder angles and the physics time since the last sample;
/// checks at every step that the counts are exactly those of the replayed physics.
fn run_and_replay(
    d: &mut Driver,
    offset: i32,
    ticks: u32,
    mut control: impl FnMut(&[f64; 4], f64) -> [f64; 4],
) -> Vec<[f64; 4]> {
    let first = d.g.link().unwrap().last_sample.unwrap();
    let mut replay = Replay::new(offset, first.tick);
    assert_eq!(d.counts(), replay.counts(), "handshake counts");
    let mut applied = first.applied;
    let mut last_tick = first.tick;
    let mut dt = 0.0;
    let mut history = vec![];
    for k in 0..5 * ticks as usize {
        let tau = control(&d.angles(), dt);
        d.command(tau);
        d.step().unwrap_or_else(|e| panic!("step {k}: {e}"));
        let s = d.g.link().unwrap().last_sample.unwrap();
        replay.advance_to(s.tick, applied);
        assert_eq!(
            d.counts(),
            replay.counts(),
            "step {k}, board tick {}",
            s.tick
        );
        assert_eq!(
            s.applied.map(i32::from),
            d.duties(),
            "step {k}: applied codes"
        );
        applied = s.applied;
        dt = f64::from(s.tick.wrapping_sub(last_tick)) / replay.cfg.rate;
        last_tick = s.tick;
        history.push(d.angles());
        if s.tick.wrapping_sub(first.tick) >= ticks {
            return history;
        }
    }
    panic!(
        "the emulator's physics did not advance {ticks} ticks in {} steps",
        5 * ticks
    );
}

/// The link tests run one at a time: each runs an emulator and a real-time
/// gateway, and two cores shared with a parallel test harness are not enough for
/// several at once.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

#[test]
fn tcp_pd_control_encoder_angles_follow_the_emulator_physics_exactly() {
    let _serial = serial();
    let emu = EmulatorProcess::spawn(&["--tcp", "127.0.0.1:0"]);
    let mut d = Driver::new(link_values(emu.tcp.as_deref().unwrap(), true, 0.5)).unwrap();
    let start = d.angles();
    let target = [start[2] + 0.2, start[3]];
    let mut last = start;
    let mut rate = [0.0; 2];
    // one second of the robot's time
    let history = run_and_replay(&mut d, 0, 1000, |a, dt| {
        if dt > 0.0 {
            rate = [(a[2] - last[2]) / dt, (a[3] - last[3]) / dt];
        }
        last = *a;
        [
            0.0,
            0.0,
            30.0 * (target[0] - a[2]) - 6.0 * rate[0],
            20.0 * (target[1] - a[3]) - 3.0 * rate[1],
        ]
    });
    // The emulator's physics is triggered by the commands (one tick per step):
    // the sampled loop converges whatever the scheduling did to the steps.
    let end = history.last().unwrap();
    // step k reports tick k (sampled before its own tick): 1001 steps reach tick 1000
    assert_eq!(history.len(), 1001, "one physics tick per step");
    assert!(
        (end[2] - target[0]).abs() < 0.03,
        "q_1 went from {} to {}, target {}",
        start[2],
        end[2],
        target[0]
    );
    assert!(
        (end[3] - target[1]).abs() < 0.03,
        "q_2 held near {}",
        target[1]
    );
    assert_eq!(d.frame_errors(), 0);
    let rtt = d.v.real(VAR.outputs.link_rtt);
    assert!(rtt > 0.0 && rtt < 0.5, "rtt {rtt} within the timeout");
}

#[test]
fn pty_link_serves_the_same_protocol() {
    let _serial = serial();
    let emu = EmulatorProcess::spawn(&["--pty"]);
    let path = emu.pty.clone().unwrap();
    assert!(path.starts_with("/dev/"), "{path}");
    let mut d = Driver::new(link_values(&path, true, 0.5)).unwrap();
    run_and_replay(&mut d, 0, 300, |_, _| [0.5, 0.4, 1.0, -0.5]);
    assert_eq!(d.frame_errors(), 0);
}

#[test]
fn counter_wraparound_through_the_link_keeps_the_angle_continuous() {
    let _serial = serial();
    let offset = i32::MAX - 1500;
    let emu = EmulatorProcess::spawn(&[
        "--tcp",
        "127.0.0.1:0",
        "--count-offset",
        &offset.to_string(),
    ]);
    let mut d = Driver::new(link_values(emu.tcp.as_deref().unwrap(), true, 0.5)).unwrap();
    let start = d.angles()[0];
    let history = run_and_replay(&mut d, offset, 500, |_, _| [1.5, 1.5, 0.0, 0.0]);
    assert!(
        d.counts()[0] < 0,
        "the raw right-wheel count has wrapped: {}",
        d.counts()[0]
    );
    // a wrap seen as a jump would be 2^32 counts = 9.6e5 rad
    for w in history.windows(2) {
        let step = w[1][0] - w[0][0];
        assert!((0.0..100.0).contains(&step), "theta_R_enc jumped by {step}");
    }
    // the angle travelled is what the robot's wheel turned, to a count
    let wheel = d.g.link().unwrap().last_sample.unwrap();
    let per_count = std::f64::consts::TAU / 28000.0;
    let turned = f64::from(wheel.counts[0].wrapping_sub(offset)) * per_count;
    assert!(turned > 0.5, "the wheel turned {turned} rad");
    let travelled = history.last().unwrap()[0] - start;
    assert!(
        (travelled - turned).abs() < 1.5 * per_count,
        "{travelled} vs {turned}"
    );
}

#[test]
fn emulator_killed_mid_run_fails_the_step_within_its_timeout() {
    let _serial = serial();
    let mut emu = EmulatorProcess::spawn(&["--tcp", "127.0.0.1:0"]);
    let timeout = 0.2;
    let mut d = Driver::new(link_values(emu.tcp.as_deref().unwrap(), true, timeout)).unwrap();
    d.command([0.1, 0.1, 0.0, 0.0]);
    for _ in 0..50 {
        d.step().unwrap();
    }
    emu.kill();
    let start = Instant::now();
    let mut err = None;
    for _ in 0..3 {
        if let Err(e) = d.step() {
            err = Some(e);
            break;
        }
    }
    let took = start.elapsed();
    let err = err.expect("a step against a dead emulator must fail");
    assert!(err.contains("lost") || err.contains("timeout"), "{err}");
    assert!(
        took < Duration::from_secs_f64(timeout + 0.1),
        "took {took:?}"
    );
    eprintln!("killed emulator: step failed after {took:?}: {err}");
}

/// SIGSTOP is asynchronous: wait (at most 2 s) until the process state is `T`.
fn wait_until_stopped(pid: u32) {
    let deadline = Instant::now() + Duration::from_secs(2);
    while Instant::now() < deadline {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        // the state follows the parenthesised command name
        if stat
            .rsplit_once(") ")
            .is_some_and(|(_, rest)| rest.starts_with('T'))
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    panic!("process {pid} did not stop");
}

#[test]
fn frozen_emulator_times_out_no_later_than_the_timeout() {
    let _serial = serial();
    let emu = EmulatorProcess::spawn(&["--tcp", "127.0.0.1:0"]);
    let timeout = 0.15;
    let mut d = Driver::new(link_values(emu.tcp.as_deref().unwrap(), true, timeout)).unwrap();
    for _ in 0..20 {
        d.step().unwrap();
    }
    nix::sys::signal::kill(emu.pid(), nix::sys::signal::Signal::SIGSTOP).unwrap();
    wait_until_stopped(emu.child.id());
    let start = Instant::now();
    let err = d.step().expect_err("a frozen emulator cannot answer");
    let took = start.elapsed();
    assert!(err.contains("within the timeout"), "{err}");
    assert!(
        took >= Duration::from_secs_f64(timeout),
        "gave up early: {took:?}"
    );
    assert!(
        took < Duration::from_secs_f64(timeout + 0.1),
        "took {took:?}"
    );
    eprintln!("frozen emulator: step failed after {took:?}");
    let _ = nix::sys::signal::kill(emu.pid(), nix::sys::signal::Signal::SIGCONT);
}

#[test]
fn watchdog_zeroes_the_motors_when_the_gateway_goes_silent() {
    let _serial = serial();
    let emu = EmulatorProcess::spawn(&[
        "--tcp",
        "127.0.0.1:0",
        "--watchdog",
        "0.05",
        "--heartbeat",
        "0",
    ]);
    let addr = emu.tcp.clone().unwrap();
    // 1. the raw link: command, go silent, read the fault and the safe state
    {
        let cfg = LinkConfig {
            endpoint: Endpoint::Tcp(addr.clone()),
            timeout: Duration::from_millis(200),
            pwm_bits: 11,
            frame_log: None,
            spin: Duration::ZERO,
        };
        let (mut link, _) = Link::open(cfg).unwrap();
        let s = link.exchange([600, -600, 300, 0]).unwrap();
        assert_eq!(s.applied, [600, -600, 300, 0]);
        assert_eq!(s.status & status::SAFE, 0);
        std::thread::sleep(Duration::from_millis(120));
        match link.heartbeat() {
            Err(LinkError::Fault { code, detail }) => {
                assert_eq!(code, nhwmm_boards::protocol::fault::WATCHDOG);
                assert!(detail >= 50, "silent for {detail} ms");
            }
            other => panic!("expected the watchdog fault frame first, got {other:?}"),
        }
        let hb = link.heartbeat().unwrap();
        assert_ne!(hb.status & status::SAFE, 0, "heartbeat says safe state");
        assert_eq!(hb.applied, [0; 4], "amplifiers at zero current");
        // and commands stay ignored
        assert_eq!(link.exchange([600, 0, 0, 0]), Err(LinkError::SafeState));
    }
}

#[test]
fn a_stalled_master_gets_the_watchdog_fault_at_its_next_step() {
    let _serial = serial();
    let emu = EmulatorProcess::spawn(&["--tcp", "127.0.0.1:0", "--watchdog", "0.05"]);
    let mut d = Driver::new(link_values(emu.tcp.as_deref().unwrap(), true, 0.2)).unwrap();
    d.command([0.5, 0.5, 0.0, 0.0]);
    for _ in 0..20 {
        d.step().unwrap();
    }
    std::thread::sleep(Duration::from_millis(120));
    let err = d.step().unwrap_err();
    assert!(err.contains("watchdog"), "{err}");
}

#[test]
fn frame_log_records_every_frame_sent_and_received() {
    let _serial = serial();
    let emu = EmulatorProcess::spawn(&["--tcp", "127.0.0.1:0", "--heartbeat", "0.02"]);
    let path = std::env::temp_dir().join(format!("nhwmm-frames-{}.log", std::process::id()));
    let mut v = link_values(emu.tcp.as_deref().unwrap(), true, 0.5);
    v.set_string(VAR.parameters.frame_log, path.to_str().unwrap());
    let mut d = Driver::new(v).unwrap();
    for _ in 0..200 {
        d.step().unwrap();
    }
    let stats = d.g.link().unwrap().stats;
    drop(d); // closes the link and joins the writer
    let text = std::fs::read_to_string(&path).unwrap();
    let lines = |dir: &str, what: &str| -> Vec<&str> {
        text.lines()
            .filter(|l| {
                let mut f = l.split(' ');
                f.nth(1) == Some(dir) && f.next() == Some(what)
            })
            .collect()
    };
    assert_eq!(lines("tx", "hello").len(), 1);
    assert_eq!(lines("rx", "hello-ack").len(), 1);
    // 200 commands and the closing zero command, each resend logged too
    let pwm = lines("tx", "pwm");
    assert_eq!(pwm.len() as u64, 201 + stats.resends, "{stats:?}");
    let mut seqs: Vec<&str> = pwm.iter().filter_map(|l| l.split(' ').nth(3)).collect();
    seqs.dedup();
    assert_eq!(seqs.len(), 201);
    let reports = lines("rx", "report");
    let late = reports
        .iter()
        .filter(|l| l.contains("(late, ignored)"))
        .count() as u64;
    assert_eq!(reports.len() as u64 - late, 200);
    assert_eq!(late, stats.late_replies);
    assert_eq!(lines("rx", "heartbeat").len() as u64, stats.heartbeats);
    assert!(
        stats.heartbeats >= 3,
        "{} heartbeats in 0.2 s at 50 Hz",
        stats.heartbeats
    );
    let _ = std::fs::remove_file(&path);
}
