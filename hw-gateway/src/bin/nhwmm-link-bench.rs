//! `nhwmm-link-bench`: measures the byte link on loopback.
//!
//! 1. Round trip: back-to-back PWM command / encoder report exchanges (no pacing):
//!    p50, p99, max.
//! 2. Real time: the gateway model in link mode with `real_time = true` at a fixed
//!    communication step for `--seconds`: step start jitter (how late each step
//!    starts after its wall-clock slot opens), round trip, overruns.
//!
//! The boards are an in-process board emulator on 127.0.0.1 (TCP, or `--pty`),
//! unless `--link` names running ones.

use clap::Parser;
use fmi_layer::{Logger, Model, Values};
use std::time::{Duration, Instant};
use NhwmmGateway::emulator::{Emulator, EmulatorConfig};
use NhwmmGateway::link::{Link, LinkConfig};
use NhwmmGateway::transport::Endpoint;
use NhwmmGateway::variables::{model_info, Var};
use NhwmmGateway::Gateway;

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
}

struct Percentiles {
    p50: Duration,
    p99: Duration,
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
        max: xs.last().copied().unwrap_or_default(),
    }
}

fn us(d: Duration) -> String {
    format!("{:.1} us", d.as_secs_f64() * 1e6)
}

fn main() {
    if let Err(e) = run(Args::parse()) {
        eprintln!("nhwmm-link-bench: {e}");
        std::process::exit(1);
    }
}

fn run(args: Args) -> Result<(), String> {
    let _emulator;
    let link = match &args.link {
        Some(l) => l.clone(),
        None => {
            let emu = Emulator::start(
                EmulatorConfig::default(),
                (!args.pty).then_some("127.0.0.1:0"),
                args.pty,
            )?;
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

    // 2. real-time steps through the gateway model
    let h = 1.0 / args.rate;
    let steps = (args.seconds * args.rate).round() as usize;
    let mut v = Values::from_starts(&model_info());
    v.set_integer(Var::mode, 1);
    v.set_string(Var::link, &link);
    v.set_boolean(Var::real_time, true);
    v.set_real(Var::timeout, 0.1);
    let log = Logger::silent();
    let mut g = Gateway::configure(&mut v, 0.0, &log)?;
    g.start(&mut v, &log)?;
    let mut lateness = Vec::with_capacity(steps);
    let mut rtts = Vec::with_capacity(steps);
    let wall = Instant::now();
    for k in 0..steps {
        g.do_step(&mut v, k as f64 * h, h, &log)?;
        lateness.push(g.last_start_lateness());
        rtts.push(Duration::from_secs_f64(v.real(Var::link_rtt)));
    }
    let took = wall.elapsed().as_secs_f64();
    let p = percentiles(lateness);
    let r = percentiles(rtts);
    println!(
        "real time ({steps} steps of {:.3} ms, {:.2} s simulated in {took:.2} s wall):",
        h * 1e3,
        steps as f64 * h
    );
    println!(
        "  step start jitter: p50 {}, p99 {}, max {}",
        us(p.p50),
        us(p.p99),
        us(p.max)
    );
    println!(
        "  round trip in the loop: p50 {}, p99 {}, max {}",
        us(r.p50),
        us(r.p99),
        us(r.max)
    );
    println!(
        "  overruns {}, frame errors {}",
        v.integer(Var::overruns),
        v.integer(Var::frame_errors)
    );
    Ok(())
}
