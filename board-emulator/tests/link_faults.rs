//! Link faults injected by a fake board server written here: corrupted, truncated,
//! duplicated, reordered and never-asked-for frames are rejected and counted while
//! the run goes on; silence, fault frames and a mismatched handshake fail it.

mod common;

use common::{link_values, Driver};
use nhwmm_boards::protocol::{encode, fault, status, Deframer, Frame, Message};
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

#[derive(Clone, Copy)]
enum Behaviour {
    /// per command: corrupted, truncated, duplicate of the last report, a report
    /// acknowledging a command never sent, the good report, a reordered one
    Inject,
    /// per command: only corrupted reports
    CorruptOnly,
    /// answers a command with a fault frame
    Fault,
    /// the handshake says 10-bit PWM
    PwmBits10,
}

fn counts(k: i32) -> [i32; 4] {
    [k, -k, 1000 + k, -1000 - k]
}

fn report(seq: u32, ack: u32, k: i32) -> Frame {
    Frame {
        seq,
        msg: Message::Report {
            ack,
            tick: k as u32,
            status: status::SESSION,
            counts: counts(k),
            applied: [0; 4],
        },
    }
}

fn corrupt(mut w: Vec<u8>) -> Vec<u8> {
    let i = w.len() / 2;
    w[i] ^= if w[i] == 0x40 { 0x20 } else { 0x40 }; // stays nonzero: one chunk
    w
}

/// A fake board on 127.0.0.1 answering one connection as `b` says; stops when
/// the gateway closes or after 10 s.
fn fake_board(b: Behaviour) -> (String, JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let handle = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        s.set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        let end = Instant::now() + Duration::from_secs(10);
        let mut d = Deframer::new();
        let mut last_cmd: Option<u32> = None;
        let mut k: i32 = 0;
        let mut buf = [0u8; 256];
        while Instant::now() < end {
            let n = match s.read(&mut buf) {
                Ok(0) => return,
                Ok(n) => n,
                Err(_) => continue,
            };
            for f in d.feed(&buf[..n]).filter_map(Result::ok).collect::<Vec<_>>() {
                match f.msg {
                    Message::Hello { nonce, .. } => {
                        let ack = Frame {
                            seq: 1,
                            msg: Message::HelloAck {
                                nonce,
                                version: 1,
                                channels: 4,
                                pwm_bits: if matches!(b, Behaviour::PwmBits10) {
                                    10
                                } else {
                                    11
                                },
                                status: status::SESSION,
                                tick: 0,
                                counts: [0; 4],
                            },
                        };
                        write(&mut s, &encode(&ack));
                    }
                    Message::Pwm { .. } if last_cmd != Some(f.seq) => {
                        last_cmd = Some(f.seq);
                        write(&mut s, &batch(b, f.seq, k));
                        k += 1;
                    }
                    _ => {} // resends of a command already answered
                }
            }
        }
    });
    (addr, handle)
}

fn write(s: &mut TcpStream, bytes: &[u8]) {
    let _ = s.write_all(bytes);
}

fn batch(b: Behaviour, cmd: u32, k: i32) -> Vec<u8> {
    let base = 10 + 4 * k as u32;
    let valid = report(base + 1, cmd, k);
    let mut out = Vec::new();
    match b {
        Behaviour::Inject => {
            out.extend(corrupt(encode(&valid).to_vec()));
            let other = encode(&report(base + 2, cmd, k + 100));
            out.extend_from_slice(&other[..other.len() / 2]); // truncated, no end delimiter
            if k > 0 {
                out.extend_from_slice(&encode(&report(base - 3, cmd - 1, k - 1)));
                // the last good one again
            }
            out.extend_from_slice(&encode(&report(base, cmd.wrapping_add(7), k + 200))); // never asked for
            out.extend_from_slice(&encode(&valid));
            out.extend_from_slice(&encode(&report(base - 1, cmd, k + 300))); // older seq, arrives later
        }
        Behaviour::CorruptOnly => {
            for _ in 0..3 {
                out.extend(corrupt(encode(&valid).to_vec()));
            }
        }
        Behaviour::Fault => out.extend_from_slice(&encode(&Frame {
            seq: base,
            msg: Message::Fault {
                code: fault::BAD_COMMAND,
                detail: 2,
            },
        })),
        Behaviour::PwmBits10 => {}
    }
    out
}

#[test]
fn corrupted_truncated_duplicated_reordered_frames_are_rejected_and_counted() {
    let (addr, board) = fake_board(Behaviour::Inject);
    let mut d = Driver::new(link_values(&addr, false, 0.5)).unwrap();
    assert_eq!(d.frame_errors(), 0);
    const K: i32 = 50;
    for k in 0..K {
        d.command([0.1, -0.1, 0.5, -0.5]);
        d.step().unwrap_or_else(|e| panic!("step {k}: {e}"));
        // the good report, and only it, came through
        assert_eq!(d.counts(), counts(k), "step {k}");
        // step 0: corrupted, truncated, never asked for; later steps also the
        // duplicate and the previous step's reordered frame
        assert_eq!(d.frame_errors(), 3 + 5 * k, "step {k}");
    }
    let stats = d.g.link().unwrap().stats;
    assert_eq!(stats.frame_errors, (5 * K - 2) as u64);
    assert_eq!(stats.exchanges, K as u64);
    assert!(
        stats.resends >= K as u64,
        "a damaged answer is asked for again: {stats:?}"
    );
    drop(d);
    board.join().unwrap();
}

#[test]
fn a_board_sending_only_damaged_frames_fails_the_step_at_the_timeout() {
    let (addr, _board) = fake_board(Behaviour::CorruptOnly);
    let timeout = 0.1;
    let mut d = Driver::new(link_values(&addr, false, timeout)).unwrap();
    let start = Instant::now();
    let err = d.step().unwrap_err();
    let took = start.elapsed();
    assert!(err.contains("no valid answer"), "{err}");
    assert!(took >= Duration::from_secs_f64(timeout));
    assert!(took < Duration::from_secs_f64(timeout + 0.1), "{took:?}");
    assert!(d.g.link().unwrap().stats.frame_errors >= 3);
}

#[test]
fn a_fault_frame_fails_the_step_with_its_reason() {
    let (addr, _board) = fake_board(Behaviour::Fault);
    let mut d = Driver::new(link_values(&addr, false, 0.5)).unwrap();
    let err = d.step().unwrap_err();
    assert!(
        err.contains("fault 3") && err.contains("out of range"),
        "{err}"
    );
}

#[test]
fn a_handshake_with_other_pwm_resolution_is_refused() {
    let (addr, _board) = fake_board(Behaviour::PwmBits10);
    let err = Driver::new(link_values(&addr, false, 0.5)).err().unwrap();
    assert!(
        err.contains("10-bit PWM") && err.contains("pwm_bits is 11"),
        "{err}"
    );
}

#[test]
fn nobody_answering_the_handshake_fails_initialization_at_the_timeout() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let start = Instant::now();
    let err = Driver::new(link_values(&addr, false, 0.1)).err().unwrap();
    let took = start.elapsed();
    assert!(
        err.contains("handshake") || err.contains("timeout"),
        "{err}"
    );
    assert!(took < Duration::from_millis(150), "{took:?}");
    drop(listener);
}

/// What a hostile peer streams once it turns hostile.
#[derive(Clone, Copy, Debug)]
enum Hostile {
    /// 'A' forever: no frame delimiter, ever
    Letters,
    /// zero bytes forever: only delimiters, empty chunks
    Zeros,
    /// one byte per millisecond of frames with a bad CRC (valid COBS, plausible length)
    Trickle,
    /// valid heartbeat frames, fresh sequence numbers, as fast as the link takes them
    Heartbeats,
}

/// A peer on 127.0.0.1 that answers the handshake and `answered` commands like a
/// board (if `answered` is `None` it does not even answer the hello), then streams
/// `h` until the gateway closes or 20 s pass.
fn hostile_board(h: Hostile, answered: Option<u32>) -> (String, JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let handle = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let end = Instant::now() + Duration::from_secs(20);
        if let Some(n) = answered {
            s.set_read_timeout(Some(Duration::from_millis(100)))
                .unwrap();
            let mut d = Deframer::new();
            let (mut buf, mut k, mut seq) = ([0u8; 256], 0u32, 1u32);
            while k < n && Instant::now() < end {
                let got = match s.read(&mut buf) {
                    Ok(0) => return,
                    Ok(got) => got,
                    Err(_) => continue,
                };
                let frames: Vec<Frame> = d.feed(&buf[..got]).filter_map(Result::ok).collect();
                for f in frames {
                    seq += 1;
                    let reply = match f.msg {
                        Message::Hello { nonce, .. } => Message::HelloAck {
                            nonce,
                            version: 1,
                            channels: 4,
                            pwm_bits: 11,
                            status: status::SESSION,
                            tick: 0,
                            counts: [0; 4],
                        },
                        Message::Pwm { .. } => {
                            k += 1;
                            report(seq, f.seq, k as i32).msg
                        }
                        _ => continue,
                    };
                    write(&mut s, &encode(&Frame { seq, msg: reply }));
                }
            }
        }
        let garbage = corrupt(encode(&report(7, 7, 7)).to_vec());
        let mut i = 0usize;
        while Instant::now() < end {
            let ok = match h {
                Hostile::Letters => s.write_all(&[b'A'; 4096]).is_ok(),
                Hostile::Zeros => s.write_all(&[0u8; 4096]).is_ok(),
                Hostile::Trickle => {
                    std::thread::sleep(Duration::from_millis(1));
                    i += 1;
                    s.write_all(&garbage[i % garbage.len()..][..1]).is_ok()
                }
                Hostile::Heartbeats => {
                    let mut burst = Vec::new();
                    for _ in 0..64 {
                        i += 1;
                        burst.extend_from_slice(&encode(&Frame {
                            seq: 1000 + i as u32,
                            msg: Message::Heartbeat {
                                status: status::SESSION,
                                tick: 0,
                                applied: [0; 4],
                            },
                        }));
                    }
                    s.write_all(&burst).is_ok()
                }
            };
            if !ok {
                return; // the gateway closed the link
            }
        }
    });
    (addr, handle)
}

/// The bound the hostile-peer tests assert: the timeout plus a generous margin for
/// a loaded machine (a timed bound, but 5x the timeout wide; before the fix these
/// calls took 1.4 s to 121 s, or forever).
const TIMEOUT: f64 = 0.2;
const MARGIN: f64 = 1.0;

fn check_bound(what: &str, took: Duration) {
    eprintln!(
        "{what}: failed after {:.1} ms (timeout {:.0} ms)",
        took.as_secs_f64() * 1e3,
        TIMEOUT * 1e3
    );
    assert!(
        took >= Duration::from_secs_f64(TIMEOUT),
        "{what}: gave up early, {took:?}"
    );
    assert!(
        took < Duration::from_secs_f64(TIMEOUT + MARGIN),
        "{what}: took {took:?}"
    );
}

#[test]
fn a_hostile_peer_cannot_hold_the_handshake_past_its_timeout() {
    for h in [Hostile::Letters, Hostile::Zeros, Hostile::Trickle] {
        let (addr, board) = hostile_board(h, None);
        let start = Instant::now();
        let err = Driver::new(link_values(&addr, false, TIMEOUT))
            .err()
            .unwrap();
        check_bound(&format!("handshake, {h:?}"), start.elapsed());
        assert!(err.contains("no valid answer"), "{h:?}: {err}");
        board.join().unwrap();
    }
}

#[test]
fn a_hostile_peer_cannot_hold_a_step_past_its_timeout() {
    for h in [
        Hostile::Letters,
        Hostile::Zeros,
        Hostile::Trickle,
        Hostile::Heartbeats,
    ] {
        let (addr, board) = hostile_board(h, Some(5));
        let mut d = Driver::new(link_values(&addr, false, TIMEOUT)).unwrap();
        for k in 0..5 {
            d.step().unwrap_or_else(|e| panic!("{h:?}, step {k}: {e}"));
        }
        let start = Instant::now();
        let err = d.step().unwrap_err();
        check_bound(&format!("step, {h:?}"), start.elapsed());
        assert!(err.contains("no valid answer"), "{h:?}: {err}");
        drop(d);
        board.join().unwrap();
    }
}
