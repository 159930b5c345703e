//! A `#![no_std]` artifact using the whole of nhwmm-protocol (see Cargo.toml): the
//! board-side state machine is instantiated with a hardware of nothing, so every
//! generic path is compiled into it.

#![no_std]

use core::panic::PanicInfo;
use nhwmm_protocol::board::{BoardLink, Hardware, Sample, Settings};
use nhwmm_protocol::{encode, Frame, Message};

struct Idle;

impl Hardware for Idle {
    fn command(&mut self, _duties: [i16; 4]) -> Sample {
        Sample::default()
    }
    fn stop(&mut self) {}
    fn sample(&mut self) -> Sample {
        Sample::default()
    }
}

/// Feeds `bytes` and a hello to a board, polls it at `now_us`; returns the bytes
/// it would send.
pub fn exercise(bytes: &[u8], now_us: u64) -> usize {
    let mut board = BoardLink::new(Settings::default(), 0);
    let hello = encode(&Frame {
        seq: 1,
        msg: Message::Hello {
            nonce: 7,
            version: nhwmm_protocol::PROTOCOL_VERSION,
            channels: 4,
        },
    });
    let mut sent = 0;
    for b in hello.iter().chain(bytes) {
        if let Some(out) = board.receive(*b, now_us, &mut Idle) {
            sent += out.bytes().len();
        }
    }
    while let Some(out) = board.poll(now_us, &mut Idle) {
        sent += out.bytes().len();
    }
    sent
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
