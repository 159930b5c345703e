//! A board's firmware loop on `nhwmm-protocol` (PROTOCOL.md section 6), run against
//! a fake UART, a fake clock and fake boards, with the gateway's side played by
//! hand: the handshake, 100 PWM commands 1 ms apart, a resend, then silence until
//! the watchdog trips. `cargo run -p nhwmm-protocol --example firmware_loop`;
//! `protocol/tests/firmware_loop.rs` runs it as a test.
//!
//! A real firmware is `#![no_std]` and `#![no_main]`: its UART, timer and PWM/encoder
//! peripherals come from its HAL; the loop is the same.

use nhwmm_protocol::board::{BoardLink, Hardware, Sample, Settings};
use nhwmm_protocol::{encode, fault, status, Deframer, Frame, Message, PROTOCOL_VERSION};
use std::collections::VecDeque;

/// The UART: bytes received from the gateway, bytes sent to it.
#[derive(Default)]
struct Uart {
    rx: VecDeque<u8>,
    tx: Vec<u8>,
}

impl Uart {
    fn read_byte(&mut self) -> Option<u8> {
        self.rx.pop_front()
    }
    fn write(&mut self, bytes: &[u8]) {
        self.tx.extend_from_slice(bytes);
    }
}

/// The boards: PWM outputs and quadrature counters (here each channel's counter
/// moves by its duty code / 100 per command).
#[derive(Default)]
struct Boards {
    duties: [i16; 4],
    counts: [i32; 4],
    tick: u32,
}

impl Hardware for Boards {
    fn command(&mut self, duties: [i16; 4]) -> Sample {
        self.duties = duties;
        self.tick += 1;
        for (c, d) in self.counts.iter_mut().zip(duties) {
            *c += i32::from(d) / 100;
        }
        self.sample()
    }
    fn stop(&mut self) {
        self.duties = [0; 4];
    }
    fn sample(&mut self) -> Sample {
        Sample {
            counts: self.counts,
            tick: self.tick,
        }
    }
}

/// One pass of the firmware's main loop (a firmware runs it forever).
fn firmware_pass(board: &mut BoardLink, uart: &mut Uart, hw: &mut Boards, now_us: u64) {
    while let Some(byte) = uart.read_byte() {
        if let Some(out) = board.receive(byte, now_us, hw) {
            uart.write(out.bytes());
        }
    }
    while let Some(out) = board.poll(now_us, hw) {
        uart.write(out.bytes());
    }
}

/// The gateway's side, by hand: sends `msg` as frame `seq`, runs one pass at
/// `now_us`, returns the frames the board sent.
fn exchange(
    board: &mut BoardLink,
    uart: &mut Uart,
    hw: &mut Boards,
    now_us: u64,
    sent: Option<(u32, Message)>,
) -> Vec<Message> {
    if let Some((seq, msg)) = sent {
        uart.rx.extend(encode(&Frame { seq, msg }).iter());
    }
    firmware_pass(board, uart, hw, now_us);
    let mut d = Deframer::new();
    let got = d
        .feed(&uart.tx)
        .map(|r| r.expect("the board sends only valid frames").msg)
        .collect();
    uart.tx.clear();
    got
}

fn main() {
    let settings = Settings {
        pwm_bits: 11,
        watchdog_us: 50_000,
        heartbeat_us: 0,
    };
    let (mut uart, mut hw) = (Uart::default(), Boards::default());
    let mut board = BoardLink::new(settings, 0);
    let hello = Message::Hello {
        nonce: 0x1234,
        version: PROTOCOL_VERSION,
        channels: 4,
    };
    let got = exchange(&mut board, &mut uart, &mut hw, 0, Some((1, hello)));
    assert!(
        matches!(
            got[..],
            [Message::HelloAck {
                nonce: 0x1234,
                pwm_bits: 11,
                ..
            }]
        ),
        "{got:?}"
    );
    for k in 1..=100u32 {
        let duties = [500, -500, 200, 0];
        let pwm = Message::Pwm { duties };
        let got = exchange(
            &mut board,
            &mut uart,
            &mut hw,
            1000 * u64::from(k),
            Some((1 + k, pwm)),
        );
        match got[..] {
            [Message::Report {
                ack,
                tick,
                counts,
                applied,
                status: st,
            }] => {
                assert_eq!(
                    (ack, tick, applied, st),
                    (1 + k, k, duties, status::SESSION)
                );
                assert_eq!(counts, [5 * k as i32, -5 * k as i32, 2 * k as i32, 0]);
            }
            _ => panic!("step {k}: {got:?}"),
        }
    }
    // the gateway did not get report 101: it sends command 101 again
    let again = Message::Pwm {
        duties: [500, -500, 200, 0],
    };
    let got = exchange(&mut board, &mut uart, &mut hw, 100_500, Some((101, again)));
    assert!(
        matches!(
            got[..],
            [Message::Report {
                ack: 101,
                tick: 100,
                ..
            }]
        ),
        "{got:?}"
    );
    assert_eq!(hw.tick, 100, "a resend is answered, not applied again");
    // then silence: the watchdog stops the motors and says so
    let got = exchange(&mut board, &mut uart, &mut hw, 150_000, None);
    assert!(got.is_empty(), "49.5 ms of silence: {got:?}");
    let got = exchange(&mut board, &mut uart, &mut hw, 200_000, None);
    assert!(
        matches!(
            got[..],
            [Message::Fault {
                code: fault::WATCHDOG,
                detail: 99
            }]
        ),
        "{got:?}"
    );
    assert_eq!(hw.duties, [0; 4]);
    println!(
        "firmware loop: handshake, 100 commands, a resend, the watchdog after 99.5 ms of silence; board state {} bytes",
        std::mem::size_of::<BoardLink>()
    );
}

// `cargo test` runs the example (protocol/Cargo.toml: `test = true`), checked step
// by step by its own assertions.
#[test]
fn the_firmware_example_runs_the_protocol() {
    main();
}
