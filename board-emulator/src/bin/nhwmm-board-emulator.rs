//! `nhwmm-board-emulator`: the prototype's boards and the NH-WMM physics in real
//! time, served over the gateway's link protocol (boards/PROTOCOL.md) on TCP and/or a
//! pseudo-terminal, so controller -> gateway -> link -> boards + robot runs
//! without hardware.
//!
//! On start it prints one line per endpoint on stdout, then `ready`:
//! `tcp 127.0.0.1:5555`, `pty /dev/pts/7`.

use clap::Parser;
use hw_gateway_emulator::{Clock, Emulator, EmulatorConfig, Pulse};
use std::io::Write;
use std::time::Duration;

use nhwmm_board_emulator as hw_gateway_emulator;
use nhwmm_boards::boards::BoardConfig;
use nhwmm_boards::realtime::{RtRequest, DEFAULT_SPIN};
use nhwmm_boards::transport::DEFAULT_TCP;
use nhwmm_robot::State;

/// When the physics ticks.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ClockArg {
    /// one tick per new PWM command, right after its report (a board sampled by its host)
    Triggered,
    /// `--rate` ticks a second on the emulator's own clock (drift reported at exit)
    FreeRunning,
}

#[derive(Parser, Debug)]
#[command(
    version,
    about = "NH-WMM board emulator: encoder/PWM/amplifier boards + robot physics in real time, over TCP and/or a pty"
)]
struct Args {
    /// Listen for TCP on this address (port 0: any free port, printed)
    #[arg(long)]
    tcp: Option<String>,
    /// Serve on a new pseudo-terminal (its path is printed)
    #[arg(long)]
    pty: bool,
    /// When the physics ticks
    #[arg(long, value_enum, default_value_t = ClockArg::Triggered)]
    clock: ClockArg,
    /// Physics rate [Hz]: the tick is 1/rate s (free-running: also how often it ticks)
    #[arg(long, default_value_t = EmulatorConfig::default().rate)]
    rate: f64,
    /// Longest internal Runge-Kutta step of the physics [s]
    #[arg(long, default_value_t = nhwmm_robot::integrate::DEFAULT_MAX_SUBSTEP)]
    max_substep: f64,
    /// Watchdog: zero current when no PWM command arrives for this long [s]
    #[arg(long, default_value_t = EmulatorConfig::default().watchdog.as_secs_f64())]
    watchdog: f64,
    /// Period of unsolicited heartbeats [s]; 0 = none
    #[arg(long, default_value_t = EmulatorConfig::default().heartbeat.as_secs_f64())]
    heartbeat: f64,
    /// Motor torque constant [N.m/A]
    #[arg(long, default_value_t = BoardConfig::default().k_t)]
    k_t: f64,
    #[arg(long, default_value_t = BoardConfig::default().gear[0])]
    gear_w: f64,
    #[arg(long, default_value_t = BoardConfig::default().gear[2])]
    gear_1: f64,
    #[arg(long, default_value_t = BoardConfig::default().gear[3])]
    gear_2: f64,
    #[arg(long, default_value_t = BoardConfig::default().encoder_lines)]
    encoder_lines: i32,
    #[arg(long, default_value_t = BoardConfig::default().pwm_bits)]
    pwm_bits: i32,
    /// Amplifier current at full duty [A]
    #[arg(long, default_value_t = BoardConfig::default().i_max)]
    i_max: f64,
    /// Amplifier current-loop bandwidth [rad/s]; 0 = ideal
    #[arg(long, default_value_t = BoardConfig::default().amp_bandwidth)]
    amp_bandwidth: f64,
    /// Added to every encoder counter (e.g. 2147483000 to exercise the wrap-around)
    #[arg(long, default_value_t = EmulatorConfig::default().count_offset, allow_hyphen_values = true)]
    count_offset: i32,
    /// Initial base CM x [m]; the initial pose defaults to the case-1 start of docs/model.md §3
    /// section 3 (`emulator::case1_state`)
    #[arg(long, allow_hyphen_values = true)]
    x_c0: Option<f64>,
    /// Initial base CM y [m]
    #[arg(long, allow_hyphen_values = true)]
    y_c0: Option<f64>,
    /// Initial heading [rad]
    #[arg(long, allow_hyphen_values = true)]
    phi0: Option<f64>,
    /// Initial absolute angle of link 1 [rad]
    #[arg(long, allow_hyphen_values = true)]
    theta_10: Option<f64>,
    /// Initial absolute angle of link 2 [rad]
    #[arg(long, allow_hyphen_values = true)]
    theta_20: Option<f64>,
    /// Disturbance pulse (case 2): force on the end-effector, world x [N]
    #[arg(long, allow_hyphen_values = true, requires = "t_dist")]
    f_dist_x: Option<f64>,
    /// Disturbance pulse: force, world y [N]
    #[arg(long, allow_hyphen_values = true, requires = "t_dist")]
    f_dist_y: Option<f64>,
    /// Disturbance pulse: start [s], counted from the first PWM command; the ticks
    /// whose start time t_k satisfies t_dist <= t_k < t_dist + T_dist (docs/model.md §2)
    #[arg(long)]
    t_dist: Option<f64>,
    /// Disturbance pulse: duration [s]
    #[arg(long = "T-dist", requires = "t_dist")]
    duration_dist: Option<f64>,
    /// SCHED_FIFO priority of the physics and link threads (1..99; with it the
    /// process's memory is locked); 0 = normal scheduling. Best effort: a refusal is
    /// printed and the emulator carries on
    #[arg(long, default_value_t = DEFAULT_RT_PRIORITY)]
    rt_priority: u8,
    /// Pin the physics and link threads to this CPU
    #[arg(long)]
    cpu: Option<usize>,
    /// Busy-wait this long, instead of sleeping, around each expected PWM command
    /// (and before each free-running tick) [µs]; 0 = always sleep
    #[arg(long, default_value_t = DEFAULT_SPIN.as_micros() as u64)]
    spin_us: u64,
    /// Exit after this many seconds (0 = run until killed)
    #[arg(long, default_value_t = 0.0)]
    exit_after: f64,
    /// Print connections, faults and rejected frames on stderr
    #[arg(long)]
    verbose: bool,
}

/// The case-1 start, with any pose the command line gives.
fn initial_state(args: &Args) -> State {
    let mut s = hw_gateway_emulator::case1_state();
    let given = [
        args.x_c0,
        args.y_c0,
        args.phi0,
        None,
        None,
        args.theta_10,
        args.theta_20,
    ];
    for (q, g) in s.q.iter_mut().zip(given) {
        if let Some(v) = g {
            *q = v;
        }
    }
    s
}

/// Below the gateway's default (`nhwmm_boards::gateway::DEFAULT_RT_PRIORITY`): on a
/// machine with one core to spare the host's loop goes first.
const DEFAULT_RT_PRIORITY: u8 = 70;

/// The pulse the command line gives, if any.
fn pulse(args: &Args) -> Option<Pulse> {
    args.t_dist.map(|t| Pulse {
        f_x: args.f_dist_x.unwrap_or(0.0),
        f_y: args.f_dist_y.unwrap_or(0.0),
        t,
        duration: args.duration_dist.unwrap_or(0.0),
    })
}

fn seconds(name: &str, s: f64) -> Result<Duration, String> {
    Duration::try_from_secs_f64(s).map_err(|_| format!("--{name} {s}: not a duration"))
}

fn main() {
    let args = Args::parse();
    if let Err(e) = run(args) {
        eprintln!("nhwmm-board-emulator: {e}");
        std::process::exit(2);
    }
}

fn run(args: Args) -> Result<(), String> {
    let mut cfg = EmulatorConfig {
        rate: args.rate,
        max_substep: args.max_substep,
        watchdog: seconds("watchdog", args.watchdog)?,
        heartbeat: seconds("heartbeat", args.heartbeat)?,
        count_offset: args.count_offset,
        verbose: args.verbose,
        initial: initial_state(&args),
        clock: match args.clock {
            ClockArg::Triggered => Clock::Triggered,
            ClockArg::FreeRunning => Clock::FreeRunning,
        },
        pulse: pulse(&args),
        rt: RtRequest {
            priority: args.rt_priority,
            cpu: args.cpu,
            spin: Duration::from_micros(args.spin_us),
        },
        ..Default::default()
    };
    let b = &mut cfg.boards;
    b.k_t = args.k_t;
    b.gear = [args.gear_w, args.gear_w, args.gear_1, args.gear_2];
    b.encoder_lines = args.encoder_lines;
    b.pwm_bits = args.pwm_bits;
    b.i_max = args.i_max;
    b.amp_bandwidth = args.amp_bandwidth;
    let tcp = match (&args.tcp, args.pty) {
        (None, false) => Some(DEFAULT_TCP.to_owned()),
        (t, _) => t.clone(),
    };
    let emu = Emulator::start(cfg, tcp.as_deref(), args.pty)?;
    let mut out = std::io::stdout().lock();
    if let Some(a) = emu.tcp_addr {
        let _ = writeln!(out, "tcp {a}");
    }
    if let Some(p) = &emu.pty_path {
        let _ = writeln!(out, "pty {}", p.display());
    }
    let _ = writeln!(out, "ready");
    let _ = out.flush();
    drop(out);
    if args.exit_after > 0.0 {
        std::thread::sleep(seconds("exit-after", args.exit_after)?);
        let board = emu.board();
        eprintln!(
            "exiting after {} s: {} commands, {} frames rejected; clock: {}",
            args.exit_after,
            board.commands.load(std::sync::atomic::Ordering::Relaxed),
            board
                .frame_errors
                .load(std::sync::atomic::Ordering::Relaxed),
            board.clock_stats().describe()
        );
        drop(emu);
        return Ok(());
    }
    loop {
        std::thread::park();
    }
}
