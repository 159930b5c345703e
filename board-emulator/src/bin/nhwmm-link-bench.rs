//! `nhwmm-link-bench`: measures the byte link on loopback.
//!
//! 1. Round trip: back-to-back PWM command / encoder report exchanges (no pacing):
//!    p50, p99, max.
//! 2. Real time: the gateway model in link mode with `real_time = true` at a fixed
//!    communication step for `--seconds`: step-start jitter (how late each step
//!    starts after its wall-clock slot opens) p50 / p99 / p99.9 / max, round trip
//!    p50 / p99, overruns, and the physics ticks between consecutive reports (a
//!    histogram: all 1 when the board's physics is locked to the steps), and the CPU
//!    time the host took from the machine meanwhile (steal, from `/proc/stat`).
//!
//! The boards are an in-process board emulator on 127.0.0.1 (TCP, or `--pty`),
//! unless `--link` names running ones. `--markdown LABEL` prints one table row
//! (tools/bench_link.sh collects them into hw-gateway/README.md's table).

use clap::Parser;
use fmi_layer::{Logger, Model, Values};
use nhwmm_board_emulator::{Clock, Emulator, EmulatorConfig};
use nhwmm_boards::link::{Link, LinkConfig};
use nhwmm_boards::realtime::{make_current_thread_realtime, Mono, RtRequest, DEFAULT_SPIN};
use nhwmm_boards::transport::Endpoint;
use nhwmm_boards::variables::{model_info, VAR};
use nhwmm_boards::Gateway;
use std::time::{Duration, Instant};

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ClockArg {
    Triggered,
    FreeRunning,
}

#[derive(Parser, Debug)]
#[command(about = "Link round-trip latency and real-time step jitter on loopback")]
struct Args {
    /// Length of the real-time run [s]
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// Communication step rate of the real-time run [Hz]
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Back-to-back exchanges for the round-trip measurement
    #[arg(long, default_value_t = 20000)]
    exchanges: usize,
    /// Use running boards at host:port or a device path instead of an in-process emulator
    #[arg(long)]
    link: Option<String>,
    /// In-process emulator over a pseudo-terminal instead of TCP
    #[arg(long)]
    pty: bool,
    /// The in-process emulator's physics clock
    #[arg(long, value_enum, default_value_t = ClockArg::Triggered)]
    clock: ClockArg,
    /// SCHED_FIFO priority of the gateway's stepping thread (its `rt_priority`); 0 = normal
    #[arg(long, default_value_t = nhwmm_boards::gateway::DEFAULT_RT_PRIORITY)]
    rt_priority: i32,
    /// SCHED_FIFO priority of the in-process emulator's threads; 0 = normal
    #[arg(long, default_value_t = 70)]
    emulator_rt_priority: u8,
    /// Pin the gateway's stepping thread to this CPU (its `rt_cpu`)
    #[arg(long)]
    cpu: Option<i32>,
    /// Pin the in-process emulator's threads to this CPU
    #[arg(long)]
    emulator_cpu: Option<usize>,
    /// Busy-wait this long instead of sleeping, on both sides (the gateway's
    /// `rt_spin`, the emulator's `--spin-us`) [µs]
    #[arg(long, default_value_t = DEFAULT_SPIN.as_micros() as u64)]
    spin_us: u64,
    /// Print the results as one markdown table row, first cell LABEL
    #[arg(long)]
    markdown: Option<String>,
    /// Instead of the link: a busy loop pinned to each CPU for this long [s],
    /// counting the gaps in which it did not run (what the host or the kernel took)
    #[arg(long)]
    stall_probe: Option<f64>,
}

struct Percentiles {
    p50: Duration,
    p99: Duration,
    p999: Duration,
    max: Duration,
}

fn percentiles(mut xs: Vec<Duration>) -> Percentiles {
    xs.sort_unstable();
    let at = |q: f64| {
        let i = ((xs.len() as f64 - 1.0) * q).round() as usize;
        xs.get(i).copied().unwrap_or_default()
    };
    Percentiles {
        p50: at(0.5),
        p99: at(0.99),
        p999: at(0.999),
        max: xs.last().copied().unwrap_or_default(),
    }
}

fn us(d: Duration) -> String {
    format!("{:.1} us", d.as_secs_f64() * 1e6)
}

fn main() {
    let args = Args::parse();
    let done = match args.stall_probe {
        Some(seconds) => stall_probe(seconds),
        None => run(args),
    };
    if let Err(e) = done {
        eprintln!("nhwmm-link-bench: {e}");
        std::process::exit(1);
    }
}

/// One busy loop per CPU, pinned, normal priority, for `seconds`: the gaps between
/// consecutive clock reads longer than 100 µs and 1 ms, and the longest. On an idle
/// machine those are the times the CPU was taken away (on a VM: by the host), which
/// no pacing can hide.
fn stall_probe(seconds: f64) -> Result<(), String> {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let probes: Vec<_> = (0..cpus)
        .map(|cpu| {
            std::thread::spawn(move || {
                let pinned = make_current_thread_realtime(&RtRequest {
                    cpu: Some(cpu),
                    ..RtRequest::default()
                });
                let (mut over_100us, mut over_1ms, mut longest) = (0u64, 0u64, Duration::ZERO);
                let start = Mono::now();
                let mut last = start;
                while last.since(start).as_secs_f64() < seconds {
                    let now = Mono::now();
                    let gap = now.since(last);
                    over_100us += u64::from(gap > Duration::from_micros(100));
                    over_1ms += u64::from(gap > Duration::from_millis(1));
                    longest = longest.max(gap);
                    last = now;
                }
                (cpu, pinned.describe(), over_100us, over_1ms, longest)
            })
        })
        .collect();
    for p in probes {
        let (cpu, pinned, over_100us, over_1ms, longest) = p
            .join()
            .map_err(|_| "a probe thread panicked".to_string())?;
        println!(
            "CPU {cpu} ({pinned}): in {seconds} s, {over_100us} gaps > 100 us, {over_1ms} > 1 ms, longest {}",
            us(longest)
        );
    }
    Ok(())
}

/// Ticks between consecutive reports: counts of 0, 1, 2, 3 or more.
fn histogram(ticks: &[u32]) -> [u64; 4] {
    let mut h = [0u64; 4];
    for w in ticks.windows(2) {
        let n = usize::try_from(w[1].wrapping_sub(w[0])).unwrap_or(usize::MAX);
        h[n.min(3)] += 1;
    }
    h
}

/// CPU time the host took from this virtual machine so far (all CPUs, the `steal`
/// column of `/proc/stat`, in its 10 ms ticks): a vCPU the host does not run cannot
/// keep any period. `None` where there is no `/proc/stat`.
fn host_steal() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let cpu = stat.lines().find(|l| l.starts_with("cpu "))?;
    let ticks: u64 = cpu.split_whitespace().nth(8)?.parse().ok()?;
    Some(Duration::from_millis(ticks * 10))
}

fn run(args: Args) -> Result<(), String> {
    let spin = Duration::from_micros(args.spin_us);
    let _emulator;
    let link = match &args.link {
        Some(l) => l.clone(),
        None => {
            let cfg = EmulatorConfig {
                clock: match args.clock {
                    ClockArg::Triggered => Clock::Triggered,
                    ClockArg::FreeRunning => Clock::FreeRunning,
                },
                rt: RtRequest {
                    priority: args.emulator_rt_priority,
                    cpu: args.emulator_cpu,
                    spin,
                },
                // the benchmark's steps never leave the watchdog silent
                ..EmulatorConfig::default()
            };
            let emu = Emulator::start(cfg, (!args.pty).then_some("127.0.0.1:0"), args.pty)?;
            let l = match (&emu.tcp_addr, &emu.pty_path) {
                (Some(a), _) => a.to_string(),
                (None, Some(p)) => p.display().to_string(),
                _ => return Err("the emulator serves nothing".into()),
            };
            _emulator = emu;
            l
        }
    };
    println!("boards: {link}");

    // 1. round trip
    let (mut raw, _) = Link::open(LinkConfig {
        endpoint: Endpoint::parse(&link)?,
        timeout: Duration::from_millis(100),
        pwm_bits: 11,
        frame_log: None,
        spin,
    })?;
    let mut rtts = Vec::with_capacity(args.exchanges);
    for _ in 0..args.exchanges {
        raw.exchange([0; 4]).map_err(|e| e.to_string())?;
        rtts.push(raw.last_rtt);
    }
    let errors = raw.stats.frame_errors;
    drop(raw);
    let p = percentiles(rtts);
    println!(
        "round trip ({} back-to-back exchanges): p50 {}, p99 {}, max {}; frame errors {errors}",
        args.exchanges,
        us(p.p50),
        us(p.p99),
        us(p.max)
    );

    // 2. real-time steps through the gateway model, on a thread of their own (the
    // gateway makes its stepping thread SCHED_FIFO)
    let h = 1.0 / args.rate;
    let steps = (args.seconds * args.rate).round() as usize;
    let mut v = Values::from_starts(&model_info());
    v.set_integer(VAR.parameters.mode.code(), 1);
    v.set_string(VAR.parameters.link, &link);
    v.set_boolean(VAR.parameters.real_time, true);
    v.set_real(VAR.parameters.timeout, 0.1);
    v.set_integer(VAR.parameters.rt_priority, args.rt_priority);
    v.set_integer(VAR.parameters.rt_cpu, args.cpu.unwrap_or(-1));
    v.set_real(VAR.parameters.rt_spin, spin.as_secs_f64());
    let stepping = std::thread::spawn(move || -> Result<_, String> {
        let log = Logger::silent();
        let mut g = Gateway::configure(&mut v, 0.0, &log)?;
        g.start(&mut v, &log)?;
        let mut lateness = Vec::with_capacity(steps);
        let mut rtts = Vec::with_capacity(steps);
        let mut ticks = Vec::with_capacity(steps);
        let wall = Instant::now();
        let steal_before = host_steal();
        for k in 0..steps {
            g.do_step(&mut v, k as f64 * h, h, &log)?;
            lateness.push(g.last_start_lateness());
            rtts.push(Duration::from_secs_f64(v.real(VAR.outputs.link_rtt)));
            ticks.push(g.link().and_then(|l| l.last_sample).map_or(0, |s| s.tick));
        }
        let took = wall.elapsed().as_secs_f64();
        let steal = steal_before
            .zip(host_steal())
            .map(|(a, b)| b.saturating_sub(a));
        Ok((lateness, rtts, ticks, took, steal, v))
    });
    let (lateness, rtts, ticks, took, steal, v) = stepping
        .join()
        .map_err(|_| "the stepping thread panicked".to_string())??;
    let p = percentiles(lateness);
    let r = percentiles(rtts);
    let hist = histogram(&ticks);
    let overruns = v.integer(VAR.outputs.overruns);
    println!(
        "real time ({steps} steps of {:.3} ms, {:.2} s simulated in {took:.2} s wall):",
        h * 1e3,
        steps as f64 * h
    );
    println!(
        "  step start jitter: p50 {}, p99 {}, p99.9 {}, max {}",
        us(p.p50),
        us(p.p99),
        us(p.p999),
        us(p.max)
    );
    println!(
        "  round trip in the loop: p50 {}, p99 {}, max {}",
        us(r.p50),
        us(r.p99),
        us(r.max)
    );
    println!(
        "  physics ticks between consecutive reports: 0: {}, 1: {}, 2: {}, 3+: {}",
        hist[0], hist[1], hist[2], hist[3]
    );
    let steal_ms = steal.map_or("-".to_string(), |d| format!("{}", d.as_millis()));
    println!(
        "  overruns {overruns}, frame errors {}; the host took {steal_ms} ms of CPU from this machine meanwhile (steal, /proc/stat)",
        v.integer(VAR.outputs.frame_errors)
    );
    if let Some(label) = &args.markdown {
        let u = |d: Duration| format!("{:.0}", d.as_secs_f64() * 1e6);
        println!(
            "| {label} | {overruns} | {} / {} / {} / {} | {} / {} | {} / {} / {} / {} | {steal_ms} |",
            u(p.p50),
            u(p.p99),
            u(p.p999),
            u(p.max),
            u(r.p50),
            u(r.p99),
            hist[0],
            hist[1],
            hist[2],
            hist[3]
        );
    }
    Ok(())
}
