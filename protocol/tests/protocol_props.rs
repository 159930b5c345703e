//! Property tests of the frame parser: whatever bytes arrive, it never panics,
//! never accepts a frame that was not sent, and is back in step at the next
//! delimiter.

use nhwmm_protocol::{encode, Deframer, Frame, Message, MAX_ENCODED};
use proptest::collection::vec;
use proptest::prelude::*;

fn message() -> impl Strategy<Value = Message> {
    prop_oneof![
        (any::<u32>(), any::<u16>(), any::<u8>()).prop_map(|(nonce, version, channels)| {
            Message::Hello {
                nonce,
                version,
                channels,
            }
        }),
        (
            any::<u32>(),
            any::<u16>(),
            any::<[u8; 3]>(),
            any::<u32>(),
            any::<[i32; 4]>()
        )
            .prop_map(|(nonce, version, b, tick, counts)| Message::HelloAck {
                nonce,
                version,
                channels: b[0],
                pwm_bits: b[1],
                status: b[2],
                tick,
                counts
            }),
        any::<[i16; 4]>().prop_map(|duties| Message::Pwm { duties }),
        (
            any::<u32>(),
            any::<u32>(),
            any::<u8>(),
            any::<[i32; 4]>(),
            any::<[i16; 4]>()
        )
            .prop_map(|(ack, tick, status, counts, applied)| Message::Report {
                ack,
                tick,
                status,
                counts,
                applied
            }),
        (any::<u8>(), any::<u32>(), any::<[i16; 4]>()).prop_map(|(status, tick, applied)| {
            Message::Heartbeat {
                status,
                tick,
                applied,
            }
        }),
        (any::<u8>(), any::<u32>()).prop_map(|(code, detail)| Message::Fault { code, detail }),
    ]
}

/// Frames with distinct sequence numbers, so "which frame was accepted" is unambiguous.
fn frames(max: usize) -> impl Strategy<Value = Vec<Frame>> {
    (any::<u32>(), vec(message(), 1..max)).prop_map(|(seq0, msgs)| {
        msgs.into_iter()
            .enumerate()
            .map(|(i, msg)| Frame {
                seq: seq0.wrapping_add(i as u32),
                msg,
            })
            .collect()
    })
}

fn cases() -> u32 {
    std::env::var("NHWMM_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

fn accepted(bytes: &[u8]) -> Vec<Frame> {
    Deframer::new().feed(bytes).filter_map(Result::ok).collect()
}

fn is_subsequence(sub: &[Frame], of: &[Frame]) -> bool {
    let mut it = of.iter();
    sub.iter().all(|f| it.any(|g| g == f))
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip { at: usize, bit: u8 },
    Set { at: usize, to: u8 },
    Insert { at: usize, byte: u8 },
    Delete { at: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip { at, bit }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, to)| Mutation::Set { at, to }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Insert { at, byte }),
        any::<usize>().prop_map(|at| Mutation::Delete { at }),
    ]
}

proptest! {
    // NHWMM_PROPTEST_CASES=20000 for a longer hunt
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn random_bytes_never_panic_and_are_never_a_frame(bytes in vec(any::<u8>(), 0..2000)) {
        let mut d = Deframer::new();
        for b in &bytes {
            if let Some(Ok(f)) = d.push(*b) {
                prop_assert!(false, "accepted a frame out of noise: {f:?}");
            }
        }
    }

    #[test]
    fn random_bytes_biased_to_zeros_and_cobs_codes(bytes in vec(prop_oneof![Just(0u8), 1u8..8, any::<u8>()], 0..2000)) {
        prop_assert!(accepted(&bytes).is_empty());
    }

    #[test]
    fn frames_survive_any_garbage_between_them(
        fs in frames(12),
        garbage in vec(vec(any::<u8>(), 0..80), 13),
    ) {
        let mut stream = Vec::new();
        for (f, g) in fs.iter().zip(&garbage) {
            stream.extend_from_slice(g);
            stream.extend_from_slice(&encode(f));
        }
        stream.extend_from_slice(&garbage[12]);
        prop_assert_eq!(accepted(&stream), fs);
    }

    #[test]
    fn a_truncated_frame_costs_only_itself(fs in frames(8), cut in any::<prop::sample::Index>(), which in any::<prop::sample::Index>()) {
        let k = which.index(fs.len());
        let mut stream = Vec::new();
        for (i, f) in fs.iter().enumerate() {
            let w = encode(f);
            if i == k {
                let n = 1 + cut.index(w.len() - 2); // keep the leading delimiter, drop the end
                stream.extend_from_slice(&w[..n]);
            } else {
                stream.extend_from_slice(&w);
            }
        }
        let mut want = fs.clone();
        want.remove(k);
        prop_assert_eq!(accepted(&stream), want);
    }

    #[test]
    fn up_to_three_bit_flips_in_a_frame_reject_that_frame_only(
        fs in frames(8),
        which in any::<prop::sample::Index>(),
        flips in vec((any::<prop::sample::Index>(), 0u8..8), 1..=3),
    ) {
        let k = which.index(fs.len());
        let mut stream = Vec::new();
        for (i, f) in fs.iter().enumerate() {
            let mut w = encode(f).to_vec();
            if i == k {
                let body = w.len() - 2;
                let before = w.clone();
                for (at, bit) in &flips {
                    w[1 + at.index(body)] ^= 1 << bit;
                }
                if w == before {
                    // the flips cancelled out: make it one real flip
                    w[1] ^= 1;
                }
            }
            stream.extend_from_slice(&w);
        }
        let mut want = fs.clone();
        want.remove(k);
        prop_assert_eq!(accepted(&stream), want);
    }

    #[test]
    fn mutations_anywhere_never_forge_a_frame_and_spare_the_untouched(
        fs in frames(10),
        muts in vec(mutation(), 1..12),
    ) {
        // spans of each frame in the original stream, delimiters included
        let mut stream = Vec::new();
        let mut spans = Vec::new();
        for f in &fs {
            let w = encode(f);
            spans.push((stream.len(), stream.len() + w.len()));
            stream.extend_from_slice(&w);
        }
        // positions refer to the original stream: apply from the back
        let len = stream.len();
        let mut placed: Vec<(usize, Mutation)> = muts
            .iter()
            .map(|m| match *m {
                Mutation::Flip { at, bit } => (at % len, Mutation::Flip { at: at % len, bit }),
                Mutation::Set { at, to } => (at % len, Mutation::Set { at: at % len, to }),
                Mutation::Insert { at, byte } => (at % (len + 1), Mutation::Insert { at: at % (len + 1), byte }),
                Mutation::Delete { at } => (at % len, Mutation::Delete { at: at % len }),
            })
            .collect();
        placed.sort_by_key(|(p, _)| std::cmp::Reverse(*p));
        let mut touched = vec![false; fs.len()];
        for (p, m) in &placed {
            for (i, (s, e)) in spans.iter().enumerate() {
                let hit = match m {
                    Mutation::Insert { .. } => *s < *p && *p < *e,
                    _ => *s <= *p && *p < *e,
                };
                touched[i] |= hit;
            }
        }
        let mut mutated = stream.clone();
        let mut deleted = std::collections::HashSet::new();
        for (_, m) in placed {
            match m {
                Mutation::Flip { at, bit } => if !deleted.contains(&at) { mutated[at] ^= 1 << bit },
                Mutation::Set { at, to } => if !deleted.contains(&at) { mutated[at] = to },
                Mutation::Insert { at, byte } => mutated.insert(at, byte),
                Mutation::Delete { at } => if deleted.insert(at) { mutated.remove(at); },
            }
        }
        let got = accepted(&mutated);
        prop_assert!(is_subsequence(&got, &fs), "forged or reordered: {got:?}");
        for (i, f) in fs.iter().enumerate() {
            if !touched[i] {
                prop_assert!(got.contains(f), "untouched frame {i} lost");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Bounded memory: however long a stream runs without a delimiter, the
    /// deframer holds at most one longest encoded frame, and reports the overrun.
    #[test]
    fn the_deframer_holds_at_most_one_frame_of_bytes(
        bytes in vec(prop_oneof![1u8..=255, Just(0u8)], 0..6000),
        run in 0usize..4000,
    ) {
        let mut d = Deframer::new();
        let stream = bytes.iter().copied().chain(std::iter::repeat_n(0x55, run)).chain([0]);
        for b in stream {
            let _ = d.push(b);
            prop_assert!(d.pending() <= MAX_ENCODED);
        }
        prop_assert_eq!(d.pending(), 0);
    }
}
