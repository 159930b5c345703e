//! Any byte stream into the frame parser: it must never panic, and every frame it
//! accepts must be exactly what the encoder makes of it (so it can only accept
//! well-formed, checksummed frames).
#![no_main]

use libfuzzer_sys::fuzz_target;
use nhwmm_protocol::{encode, Deframer};

fuzz_target!(|data: &[u8]| {
    let mut d = Deframer::new();
    for b in data {
        if let Some(Ok(frame)) = d.push(*b) {
            let wire = encode(&frame);
            assert_eq!(&wire[1..wire.len() - 1], d.last_chunk());
        }
    }
});
