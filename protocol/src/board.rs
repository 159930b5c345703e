//! The board's side of the link (`PROTOCOL.md` sections 3 to 5), as a state machine
//! without I/O: what a board's firmware loop calls. Feed it every received byte
//! ([`BoardLink::receive`]) and call [`BoardLink::poll`] now and then (every
//! millisecond or so: it runs the watchdog and the heartbeat); send what they
//! return. The hardware (amplifiers, counters, the board's clock) is behind the
//! [`Hardware`] trait; time is a monotonic microsecond count the caller passes in.
//!
//! It owns the handshake (version check, the session, clearing the safe state),
//! the sequence numbers (its own, and the freshness of the gateway's commands: a
//! resend is answered again without being applied twice, an older command is
//! ignored), the PWM command checks (session open, codes within `+-N`), the
//! watchdog (zero current and a fault frame after a silence, until the next
//! handshake) and heartbeats. Fixed memory, no allocation.
//!
//! The board emulator (`nhwmm-board-emulator`) runs exactly this code; the loop of
//! a firmware is in `PROTOCOL.md` section 6 and `examples/firmware_loop.rs`.

use crate::wire::{
    encode, fault, seq_after, status, Deframer, Frame, FrameError, Message, Wire, CHANNELS,
    PROTOCOL_VERSION,
};

/// What the boards sample for a report: the counters and the board's time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sample {
    /// the raw signed 32-bit encoder counters, in channel order
    pub counts: [i32; CHANNELS],
    /// the board's time, in board ticks (the emulator: physics ticks completed)
    pub tick: u32,
}

/// The boards' hardware as the state machine drives it.
pub trait Hardware {
    /// A PWM command: drive the amplifiers with `duties` from now on and sample the
    /// counters at that moment (the report carries the sample). Called once per new
    /// command (with zero codes in the safe state), never for a resend.
    fn command(&mut self, duties: [i16; CHANNELS]) -> Sample;
    /// Zero current on every channel (a handshake, the watchdog, a fault).
    fn stop(&mut self);
    /// A handshake opens a session, before its [`Hardware::stop`] and the sample
    /// its acknowledgement carries: hardware that starts each session afresh (the
    /// board emulator puts its robot back at its initial state) does so here.
    fn open_session(&mut self) {}
    /// The counters and the time now, commanding nothing (hello-ack, heartbeat).
    fn sample(&mut self) -> Sample;
    /// A fault the hardware detected since the last call, if any: `(code, detail)`
    /// (see [`fault`]). The board goes to its safe state and reports it.
    fn fault(&mut self) -> Option<(u8, u32)> {
        None
    }
}

/// The board's constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Settings {
    /// the PWM resolution, bits: codes are `-N..N`, `N = 2^(pwm_bits-1) - 1`
    pub pwm_bits: u8,
    /// a session's silence (no PWM command) after which the amplifiers go to zero
    /// current, microseconds
    pub watchdog_us: u64,
    /// period of unsolicited heartbeats while a session is open, microseconds;
    /// zero: none
    pub heartbeat_us: u64,
}

impl Default for Settings {
    /// The emulator's defaults: 11-bit PWM, 0.25 s watchdog, 0.1 s heartbeat.
    fn default() -> Self {
        Self {
            pwm_bits: 11,
            watchdog_us: 250_000,
            heartbeat_us: 100_000,
        }
    }
}

impl Settings {
    /// The largest duty code, `N = 2^(pwm_bits-1) - 1`.
    pub fn duty_max(&self) -> i32 {
        let bits = u32::from(self.pwm_bits.clamp(2, 16));
        (1i32 << (bits - 1)) - 1
    }
}

/// What a received frame or a [`BoardLink::poll`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// a chunk that is not a frame (bad COBS, CRC, type, length, oversize)
    Rejected(FrameError),
    /// a hello: a session is open, the safe state cleared, the duties zeroed
    SessionOpened {
        /// the hello's nonce
        nonce: u32,
    },
    /// a hello of another protocol version, refused with a `fault` frame
    VersionRefused {
        /// the version the gateway asked for
        version: u16,
    },
    /// a new PWM command, applied (or, in the safe state, ignored) and answered
    Command {
        /// its sequence number
        seq: u32,
        /// the codes now applied (zero in the safe state)
        applied: [i16; CHANNELS],
    },
    /// the gateway's resend of the last command: answered again, not applied again
    Repeated {
        /// its sequence number
        seq: u32,
    },
    /// a command older than the last one: ignored, no answer
    Stale {
        /// its sequence number
        seq: u32,
    },
    /// a PWM command before any handshake: answered with a `fault` frame
    NoSession,
    /// a PWM code outside `+-N`: not applied, answered with a `fault` frame
    OutOfRange {
        /// the first channel out of range
        channel: u8,
    },
    /// the gateway's heartbeat, answered with the board's
    Heartbeat,
    /// the gateway reports a fault
    PeerFault {
        /// the fault code
        code: u8,
        /// its detail
        detail: u32,
    },
    /// a frame only a board sends (hello-ack, report): ignored
    WrongDirection {
        /// its type
        kind: u8,
    },
    /// `poll`: the watchdog tripped; amplifiers at zero current, `fault` sent
    WatchdogTripped {
        /// milliseconds since the last command
        silent_ms: u32,
    },
    /// `poll`: the hardware reported a fault; safe state, `fault` sent in a session
    HardwareFault {
        /// the fault code
        code: u8,
        /// its detail
        detail: u32,
    },
    /// `poll`: a periodic heartbeat
    HeartbeatDue,
}

impl Event {
    /// Whether it counts as a rejected frame (the emulator's `frame_errors`).
    pub fn is_rejection(&self) -> bool {
        matches!(
            self,
            Self::Rejected(_) | Self::Stale { .. } | Self::WrongDirection { .. }
        )
    }
}

/// What one call produced: what happened, and the frame to send, if any.
#[derive(Debug, Clone, Copy)]
pub struct Output {
    /// what happened
    pub event: Event,
    /// the frame to send back, if any
    pub reply: Option<Wire>,
}

impl Output {
    /// The bytes to send (empty if there is nothing to send).
    pub fn bytes(&self) -> &[u8] {
        self.reply.as_deref().unwrap_or_default()
    }
}

/// The board's side of the link: one per byte stream (a UART, a connection).
#[derive(Debug, Clone)]
pub struct BoardLink {
    settings: Settings,
    deframer: Deframer,
    /// this board's sequence number, +1 per frame sent
    tx_seq: u32,
    /// the last accepted command's (or the hello's) sequence number
    last_cmd: Option<u32>,
    /// the report answering the last command, for a resend
    last_report: Option<Message>,
    session: bool,
    safe: bool,
    applied: [i16; CHANNELS],
    /// when the last command of the session arrived (the watchdog's start)
    last_command_us: Option<u64>,
    next_heartbeat_us: u64,
}

impl BoardLink {
    /// A board with no session open, not safe, duties zero; `now_us` starts the
    /// heartbeat clock.
    pub fn new(settings: Settings, now_us: u64) -> Self {
        Self {
            settings,
            deframer: Deframer::new(),
            tx_seq: 0,
            last_cmd: None,
            last_report: None,
            session: false,
            safe: false,
            applied: [0; CHANNELS],
            last_command_us: None,
            next_heartbeat_us: now_us.saturating_add(settings.heartbeat_us),
        }
    }

    /// Its constants.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The status byte (see [`status`]).
    pub fn status(&self) -> u8 {
        let mut st = 0;
        if self.safe {
            st |= status::SAFE;
        }
        if self.session {
            st |= status::SESSION;
        }
        st
    }

    /// The codes the amplifiers follow (zero in the safe state).
    pub fn applied(&self) -> [i16; CHANNELS] {
        self.applied
    }

    /// The parser's view of the last chunk (for logs).
    pub fn last_chunk(&self) -> &[u8] {
        self.deframer.last_chunk()
    }

    fn frame(&mut self, msg: Message) -> Wire {
        self.tx_seq = self.tx_seq.wrapping_add(1);
        encode(&Frame {
            seq: self.tx_seq,
            msg,
        })
    }

    fn out(&mut self, event: Event, reply: Option<Message>) -> Output {
        Output {
            event,
            reply: reply.map(|m| self.frame(m)),
        }
    }

    fn heartbeat(&self, hw: &mut impl Hardware) -> Message {
        Message::Heartbeat {
            status: self.status(),
            tick: hw.sample().tick,
            applied: self.applied,
        }
    }

    fn enter_safe_state(&mut self, hw: &mut impl Hardware) {
        self.safe = true;
        self.applied = [0; CHANNELS];
        self.last_report = None;
        hw.stop();
    }

    /// Takes one received byte; when it completes a chunk, says what the frame did
    /// and gives the answer to send, if any.
    pub fn receive(&mut self, byte: u8, now_us: u64, hw: &mut impl Hardware) -> Option<Output> {
        let frame = match self.deframer.push(byte)? {
            Ok(f) => f,
            Err(e) => return Some(self.out(Event::Rejected(e), None)),
        };
        Some(self.handle(frame, now_us, hw))
    }

    fn handle(&mut self, frame: Frame, now_us: u64, hw: &mut impl Hardware) -> Output {
        match frame.msg {
            Message::Hello { nonce, version, .. } => {
                if version != PROTOCOL_VERSION {
                    return self.out(
                        Event::VersionRefused { version },
                        Some(Message::Fault {
                            code: fault::VERSION,
                            detail: u32::from(PROTOCOL_VERSION),
                        }),
                    );
                }
                self.session = true;
                self.safe = false;
                self.applied = [0; CHANNELS];
                self.last_cmd = Some(frame.seq);
                self.last_report = None;
                self.last_command_us = None;
                hw.open_session();
                hw.stop();
                let s = hw.sample();
                let ack = Message::HelloAck {
                    nonce,
                    version: PROTOCOL_VERSION,
                    channels: CHANNELS as u8,
                    pwm_bits: self.settings.pwm_bits,
                    status: self.status(),
                    tick: s.tick,
                    counts: s.counts,
                };
                self.out(Event::SessionOpened { nonce }, Some(ack))
            }
            Message::Pwm { duties } => self.command(frame.seq, duties, now_us, hw),
            Message::Heartbeat { .. } => {
                let hb = self.heartbeat(hw);
                self.out(Event::Heartbeat, Some(hb))
            }
            Message::Fault { code, detail } => self.out(Event::PeerFault { code, detail }, None),
            Message::HelloAck { .. } | Message::Report { .. } => self.out(
                Event::WrongDirection {
                    kind: frame.msg.kind(),
                },
                None,
            ),
        }
    }

    fn command(
        &mut self,
        seq: u32,
        duties: [i16; CHANNELS],
        now_us: u64,
        hw: &mut impl Hardware,
    ) -> Output {
        if !self.session {
            let f = Message::Fault {
                code: fault::NO_SESSION,
                detail: 0,
            };
            return self.out(Event::NoSession, Some(f));
        }
        if let Some(last) = self.last_cmd {
            if seq == last {
                if let Some(report) = self.last_report {
                    // the same sample again, under a new board sequence number;
                    // a command all the same: it feeds the watchdog
                    self.last_command_us = Some(now_us);
                    return self.out(Event::Repeated { seq }, Some(report));
                }
            } else if !seq_after(seq, last) {
                return self.out(Event::Stale { seq }, None);
            }
        }
        let n = self.settings.duty_max();
        if let Some(ch) = duties.iter().position(|d| i32::from(*d).abs() > n) {
            let f = Message::Fault {
                code: fault::BAD_COMMAND,
                detail: ch as u32,
            };
            return self.out(Event::OutOfRange { channel: ch as u8 }, Some(f));
        }
        self.last_cmd = Some(seq);
        // in the safe state a command is taken (the board still samples on it) with
        // zero current, and does not feed the watchdog
        if !self.safe {
            self.applied = duties;
            self.last_command_us = Some(now_us);
        }
        let sample = hw.command(self.applied);
        let report = Message::Report {
            ack: seq,
            tick: sample.tick,
            status: self.status(),
            counts: sample.counts,
            applied: self.applied,
        };
        self.last_report = (!self.safe).then_some(report);
        self.out(
            Event::Command {
                seq,
                applied: self.applied,
            },
            Some(report),
        )
    }

    /// Runs the hardware-fault check, the watchdog and the heartbeat at `now_us`;
    /// returns one thing to send at a time (call it until it returns `None`).
    pub fn poll(&mut self, now_us: u64, hw: &mut impl Hardware) -> Option<Output> {
        if let Some((code, detail)) = hw.fault() {
            if !self.safe {
                self.enter_safe_state(hw);
            }
            let f = self.session.then_some(Message::Fault { code, detail });
            return Some(self.out(Event::HardwareFault { code, detail }, f));
        }
        if let (true, false, Some(last)) = (self.session, self.safe, self.last_command_us) {
            let silent = now_us.saturating_sub(last);
            if silent > self.settings.watchdog_us {
                self.enter_safe_state(hw);
                let silent_ms = u32::try_from(silent / 1000).unwrap_or(u32::MAX);
                let f = Message::Fault {
                    code: fault::WATCHDOG,
                    detail: silent_ms,
                };
                return Some(self.out(Event::WatchdogTripped { silent_ms }, Some(f)));
            }
        }
        if self.settings.heartbeat_us > 0 && now_us >= self.next_heartbeat_us {
            self.next_heartbeat_us = now_us.saturating_add(self.settings.heartbeat_us);
            if self.session {
                let hb = self.heartbeat(hw);
                return Some(self.out(Event::HeartbeatDue, Some(hb)));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::MAX_WIRE;
    extern crate std;
    use std::vec::Vec;

    /// Counters that move by the applied duty per command; records the calls.
    #[derive(Default)]
    struct Fake {
        counts: [i32; CHANNELS],
        duties: [i16; CHANNELS],
        tick: u32,
        commands: u32,
        stops: u32,
        fault: Option<(u8, u32)>,
    }

    impl Hardware for Fake {
        fn command(&mut self, duties: [i16; CHANNELS]) -> Sample {
            self.commands += 1;
            self.duties = duties;
            self.tick += 1;
            for (c, d) in self.counts.iter_mut().zip(duties) {
                *c += i32::from(d);
            }
            self.sample()
        }
        fn stop(&mut self) {
            self.stops += 1;
            self.duties = [0; CHANNELS];
        }
        fn sample(&mut self) -> Sample {
            Sample {
                counts: self.counts,
                tick: self.tick,
            }
        }
        fn fault(&mut self) -> Option<(u8, u32)> {
            self.fault.take()
        }
    }

    /// Feeds a frame; returns the outputs and the decoded replies.
    fn send(
        b: &mut BoardLink,
        hw: &mut Fake,
        seq: u32,
        msg: Message,
        now: u64,
    ) -> (Event, Vec<Frame>) {
        let wire = encode(&Frame { seq, msg });
        let outs: Vec<Output> = wire.iter().filter_map(|x| b.receive(*x, now, hw)).collect();
        assert_eq!(outs.len(), 1, "{outs:?}");
        (outs[0].event, replies(&outs))
    }

    fn replies(outs: &[Output]) -> Vec<Frame> {
        let mut d = Deframer::new();
        outs.iter()
            .flat_map(|o| o.bytes().to_vec())
            .filter_map(|x| d.push(x))
            .map(|r| r.unwrap())
            .collect()
    }

    fn hello(nonce: u32) -> Message {
        Message::Hello {
            nonce,
            version: PROTOCOL_VERSION,
            channels: 4,
        }
    }

    #[test]
    fn handshake_command_resend_stale_and_range() {
        let mut hw = Fake::default();
        let mut b = BoardLink::new(Settings::default(), 0);
        // a command before the handshake
        let (ev, r) = send(&mut b, &mut hw, 1, Message::Pwm { duties: [1; 4] }, 0);
        assert_eq!(ev, Event::NoSession);
        assert!(matches!(
            r[0].msg,
            Message::Fault {
                code: fault::NO_SESSION,
                ..
            }
        ));
        let (ev, r) = send(&mut b, &mut hw, 10, hello(77), 0);
        assert_eq!(ev, Event::SessionOpened { nonce: 77 });
        match r[0].msg {
            Message::HelloAck {
                nonce,
                pwm_bits,
                status: st,
                ..
            } => {
                assert_eq!((nonce, pwm_bits, st), (77, 11, status::SESSION));
            }
            ref m => panic!("{m:?}"),
        }
        let (ev, r) = send(
            &mut b,
            &mut hw,
            11,
            Message::Pwm {
                duties: [5, -5, 0, 1],
            },
            10,
        );
        assert_eq!(
            ev,
            Event::Command {
                seq: 11,
                applied: [5, -5, 0, 1]
            }
        );
        let first = r[0];
        assert!(matches!(
            first.msg,
            Message::Report {
                ack: 11,
                tick: 1,
                counts: [5, -5, 0, 1],
                ..
            }
        ));
        // the resend: the same report, a new board seq, not applied again
        let (ev, r) = send(
            &mut b,
            &mut hw,
            11,
            Message::Pwm {
                duties: [5, -5, 0, 1],
            },
            20,
        );
        assert_eq!(ev, Event::Repeated { seq: 11 });
        assert_eq!(r[0].msg, first.msg);
        assert!(seq_after(r[0].seq, first.seq));
        assert_eq!(hw.commands, 1);
        // an older one: ignored, counted as a rejection
        let (ev, r) = send(&mut b, &mut hw, 10, Message::Pwm { duties: [9; 4] }, 30);
        assert_eq!(ev, Event::Stale { seq: 10 });
        assert!(ev.is_rejection() && r.is_empty());
        // out of range on channel 2 (N = 1023)
        let (ev, r) = send(
            &mut b,
            &mut hw,
            12,
            Message::Pwm {
                duties: [0, 0, 1024, 0],
            },
            40,
        );
        assert_eq!(ev, Event::OutOfRange { channel: 2 });
        assert!(matches!(
            r[0].msg,
            Message::Fault {
                code: fault::BAD_COMMAND,
                detail: 2
            }
        ));
        assert_eq!(b.applied(), [5, -5, 0, 1]);
        // frames of the other direction, and garbage
        let (ev, _) = send(
            &mut b,
            &mut hw,
            13,
            Message::Fault { code: 9, detail: 1 },
            50,
        );
        assert_eq!(ev, Event::PeerFault { code: 9, detail: 1 });
        let noise: Vec<Output> = [0u8, 7, 7, 7, 0]
            .iter()
            .filter_map(|x| b.receive(*x, 60, &mut hw))
            .collect();
        assert!(matches!(noise[0].event, Event::Rejected(_)) && noise[0].reply.is_none());
        // another version
        let (ev, r) = send(
            &mut b,
            &mut hw,
            14,
            Message::Hello {
                nonce: 1,
                version: 2,
                channels: 4,
            },
            70,
        );
        assert_eq!(ev, Event::VersionRefused { version: 2 });
        assert!(matches!(
            r[0].msg,
            Message::Fault {
                code: fault::VERSION,
                detail: 1
            }
        ));
    }

    #[test]
    fn watchdog_trips_zeroes_the_amplifiers_until_the_next_hello() {
        let mut hw = Fake::default();
        let s = Settings {
            watchdog_us: 20_000,
            heartbeat_us: 0,
            ..Default::default()
        };
        let mut b = BoardLink::new(s, 0);
        send(&mut b, &mut hw, 1, hello(1), 0);
        // no command yet: the watchdog does not run
        assert!(b.poll(1_000_000, &mut hw).is_none());
        send(
            &mut b,
            &mut hw,
            2,
            Message::Pwm {
                duties: [100, -100, 5, 0],
            },
            1_000_000,
        );
        assert!(
            b.poll(1_020_000, &mut hw).is_none(),
            "20 ms is not more than 20 ms"
        );
        let stops = hw.stops;
        let out = b.poll(1_030_500, &mut hw).unwrap();
        assert_eq!(out.event, Event::WatchdogTripped { silent_ms: 30 });
        assert!(matches!(
            replies(&[out])[0].msg,
            Message::Fault {
                code: fault::WATCHDOG,
                detail: 30
            }
        ));
        assert_eq!(hw.stops, stops + 1);
        assert_eq!(b.applied(), [0; 4]);
        assert_ne!(b.status() & status::SAFE, 0);
        assert!(b.poll(2_000_000, &mut hw).is_none(), "trips once");
        // commands are answered with SAFE and zero codes, not applied
        let (_, r) = send(
            &mut b,
            &mut hw,
            3,
            Message::Pwm { duties: [7; 4] },
            2_000_000,
        );
        assert!(
            matches!(r[0].msg, Message::Report { status: st, applied: [0, 0, 0, 0], .. } if st & status::SAFE != 0)
        );
        assert_eq!(
            (hw.commands, hw.duties),
            (2, [0; 4]),
            "taken with zero current"
        );
        // a heartbeat says so too
        let (_, r) = send(
            &mut b,
            &mut hw,
            4,
            Message::Heartbeat {
                status: 0,
                tick: 0,
                applied: [0; 4],
            },
            2_000_000,
        );
        assert!(
            matches!(r[0].msg, Message::Heartbeat { status: st, .. } if st & status::SAFE != 0)
        );
        // a new handshake clears it
        send(&mut b, &mut hw, 5, hello(2), 2_000_000);
        let (_, r) = send(
            &mut b,
            &mut hw,
            6,
            Message::Pwm { duties: [7; 4] },
            2_000_000,
        );
        assert!(matches!(
            r[0].msg,
            Message::Report {
                status: status::SESSION,
                applied: [7, 7, 7, 7],
                ..
            }
        ));
    }

    #[test]
    fn heartbeats_and_hardware_faults_in_a_session_only() {
        let mut hw = Fake::default();
        let s = Settings {
            heartbeat_us: 100,
            ..Default::default()
        };
        let mut b = BoardLink::new(s, 0);
        assert!(b.poll(150, &mut hw).is_none(), "no session: no heartbeat");
        send(&mut b, &mut hw, 1, hello(1), 150);
        assert!(b.poll(200, &mut hw).is_none());
        let out = b.poll(250, &mut hw).unwrap();
        assert_eq!(out.event, Event::HeartbeatDue);
        assert!(out.bytes().len() <= MAX_WIRE);
        assert!(b.poll(300, &mut hw).is_none());
        hw.fault = Some((fault::PHYSICS, 0));
        let out = b.poll(300, &mut hw).unwrap();
        assert_eq!(
            out.event,
            Event::HardwareFault {
                code: fault::PHYSICS,
                detail: 0
            }
        );
        assert!(matches!(
            replies(&[out])[0].msg,
            Message::Fault {
                code: fault::PHYSICS,
                ..
            }
        ));
        assert_ne!(b.status() & status::SAFE, 0);
    }
}
