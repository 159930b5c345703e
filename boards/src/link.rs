//! The gateway's side of the byte link (see `PROTOCOL.md`): the version handshake,
//! then one PWM command and one encoder report per communication step, with every
//! received frame checked (COBS, CRC, type, length, the board's sequence number,
//! the acknowledged command) and the bad ones rejected and counted.
//!
//! Faults the run continues through: corrupted, truncated, oversize, duplicated and
//! reordered frames, answers to earlier commands, stray heartbeats; a damaged or
//! missing answer makes the gateway send the same command again (same sequence
//! number; the board applies it once and answers again). Faults that fail the step:
//! the link closing or erroring, no valid answer within `timeout`, a fault frame,
//! a board in its safe state, a handshake refused or mismatched.

use crate::boards::JOINTS;
use crate::framelog::{Direction, FrameLog, Note};
use crate::protocol::{
    self, encode, fault, seq_after, status, Deframer, Frame, FrameError, Message, PROTOCOL_VERSION,
};
use crate::transport::{Endpoint, Transport, TransportError};
use std::collections::VecDeque;
use std::path::Path;
use std::time::{Duration, Instant};

/// What a report (or the handshake) says about the boards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoardSample {
    /// the encoder counts, modulo 2^32
    pub counts: [i32; JOINTS],
    /// board time, in board ticks
    pub tick: u32,
    /// the board status byte (see `protocol::status`)
    pub status: u8,
    /// the duty codes the boards apply
    pub applied: [i16; JOINTS],
}

/// Counters of one link, cumulative since it was opened.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// frames rejected: bad COBS/CRC/type/length, oversize, duplicated or
    /// reordered sequence numbers, answers to commands never sent, wrong direction
    pub frame_errors: u64,
    /// valid answers to earlier commands (after a resend), ignored
    pub late_replies: u64,
    /// commands sent again after a damaged or missing answer
    pub resends: u64,
    /// heartbeats received
    pub heartbeats: u64,
    /// PWM commands exchanged
    pub exchanges: u64,
}

/// Why a link operation failed; the message says what to do.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkError {
    /// no answer within the timeout
    Timeout {
        /// how long the link waited
        waited: Duration,
    },
    /// the other end closed the link
    Closed(String),
    /// an I/O error of the transport
    Io(String),
    /// the boards reported a fault
    Fault {
        /// the fault code (see `protocol::fault`)
        code: u8,
        /// what the fault code says it carries
        detail: u32,
    },
    /// the boards are in their safe state (watchdog tripped)
    SafeState,
    /// the version handshake failed
    Handshake(String),
}

impl std::fmt::Display for LinkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Timeout { waited } => write!(
                f,
                "no valid answer from the boards within the timeout ({:.1} ms)",
                waited.as_secs_f64() * 1e3
            ),
            Self::Closed(why) => write!(f, "the link to the boards was lost: {why}"),
            Self::Io(why) => write!(f, "link I/O error: {why}"),
            Self::Fault { code, detail } => write!(
                f,
                "the boards reported fault {code} ({}), detail {detail}",
                fault::describe(*code)
            ),
            Self::SafeState => write!(
                f,
                "the boards are in their safe state (watchdog tripped: motors held at zero current); a new handshake is needed"
            ),
            Self::Handshake(why) => write!(f, "handshake with the boards failed: {why}"),
        }
    }
}

impl LinkError {
    /// A timeout of the transport (a write that could not finish) says how long
    /// the whole call waited, from `start`.
    fn since(self, start: Instant) -> Self {
        match self {
            Self::Timeout { waited } if waited.is_zero() => Self::Timeout {
                waited: start.elapsed(),
            },
            e => e,
        }
    }
}

impl From<TransportError> for LinkError {
    fn from(e: TransportError) -> Self {
        match e {
            TransportError::Timeout => Self::Timeout {
                waited: Duration::ZERO,
            },
            TransportError::Closed(why) => Self::Closed(why),
            TransportError::Io(e) => Self::Io(e.to_string()),
        }
    }
}

/// Settings of a link.
#[derive(Debug, Clone)]
pub struct LinkConfig {
    /// where the boards are
    pub endpoint: Endpoint,
    /// the longest any open or exchange may wait
    pub timeout: Duration,
    /// the gateway's `pwm_bits`; the boards must agree
    pub pwm_bits: u8,
    /// where to write the frame log, if anywhere
    pub frame_log: Option<std::path::PathBuf>,
    /// how long an exchange busy-waits for the report before it sleeps in
    /// `poll(2)` (zero: it sleeps at once); see [`Transport::read_spinning`]. TCP
    /// only: the kernel moves a serial device's bytes in a worker thread, which a
    /// spinning real-time thread would keep off its CPU.
    pub spin: Duration,
}

impl LinkConfig {
    /// Silence after which a command is sent again: a quarter of the timeout, so a
    /// lost answer costs at most that and three more tries fit before giving up.
    fn resend_interval(&self) -> Duration {
        (self.timeout / 4).max(Duration::from_micros(200))
    }
}

/// Bytes read at most per `read(2)`: the most the link scans between two looks at
/// the clock.
const RX_CHUNK: usize = 512;

enum Event {
    Frame(Frame),
    Bad(FrameError),
    /// `until` passed (quiet link, or bytes that made no frame)
    Silence,
}

/// An open session with the boards.
pub struct Link {
    cfg: LinkConfig,
    transport: Transport,
    deframer: Deframer,
    /// bytes read but not yet parsed (they may hold the next answer)
    rx: VecDeque<u8>,
    tx_seq: u32,
    board_seq: Option<u32>,
    log: Option<FrameLog>,
    /// counters since the link was opened
    pub stats: LinkStats,
    /// round trip of the last exchange
    pub last_rtt: Duration,
    /// what the board said in the handshake
    pub board_pwm_bits: u8,
    /// the last sample received (handshake or report)
    pub last_sample: Option<BoardSample>,
}

fn nonce() -> u32 {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos() ^ (d.as_secs() as u32).rotate_left(16))
        .unwrap_or(0);
    t ^ std::process::id().rotate_left(7)
}

impl Link {
    /// Opens the transport and makes the handshake, all within `cfg.timeout`;
    /// returns the counters as the board holds them now.
    pub fn open(cfg: LinkConfig) -> Result<(Self, BoardSample), String> {
        let deadline = Instant::now() + cfg.timeout;
        let transport = Transport::open(&cfg.endpoint, deadline)
            .map_err(|e| format!("cannot reach the boards ({}): {e}", cfg.endpoint))?;
        let log = match &cfg.frame_log {
            Some(p) => Some(FrameLog::create(
                Path::new(p),
                &format!("NhwmmGateway frame log, {}", cfg.endpoint),
            )?),
            None => None,
        };
        let mut link = Self {
            transport,
            deframer: Deframer::new(),
            rx: VecDeque::with_capacity(1024),
            tx_seq: 0,
            board_seq: None,
            log,
            stats: LinkStats::default(),
            last_rtt: Duration::ZERO,
            board_pwm_bits: 0,
            last_sample: None,
            cfg,
        };
        let start = Instant::now();
        let sample = link
            .handshake(deadline)
            .map_err(|e| e.since(start))
            .map_err(|e| format!("{} ({})", e, link.cfg.endpoint))?;
        Ok((link, sample))
    }

    fn next_seq(&mut self) -> u32 {
        self.tx_seq = self.tx_seq.wrapping_add(1);
        self.tx_seq
    }

    fn send(&mut self, frame: &Frame, deadline: Instant) -> Result<(), LinkError> {
        let wire = encode(frame);
        if let Some(log) = &mut self.log {
            let inner = wire
                .get(1..wire.len().saturating_sub(1))
                .unwrap_or_default();
            log.record(Direction::Tx, Note::Plain, inner);
        }
        self.transport.write_all(&wire, deadline)?;
        Ok(())
    }

    fn log_rx(&mut self, accepted: bool, note: Note) {
        if let Some(log) = &mut self.log {
            let dir = if accepted {
                Direction::Rx
            } else {
                Direction::RxRejected
            };
            log.record(dir, note, self.deframer.last_chunk());
        }
    }

    /// The next parsed chunk, reading as needed, or `Silence` once `until` has
    /// passed, whatever arrives: a peer streaming bytes that never complete a frame
    /// (no delimiter, or only delimiters) does not hold the call past `until`. The
    /// clock is read after every read of at most [`RX_CHUNK`] bytes, so at most that
    /// many bytes are scanned past `until`. Until `spin_until` it waits for bytes
    /// spinning rather than sleeping.
    fn next_event(
        &mut self,
        spin_until: Option<Instant>,
        until: Instant,
    ) -> Result<Event, LinkError> {
        loop {
            while let Some(b) = self.rx.pop_front() {
                match self.deframer.push(b) {
                    Some(Ok(f)) => return Ok(Event::Frame(f)),
                    Some(Err(e)) => return Ok(Event::Bad(e)),
                    None => {}
                }
            }
            if Instant::now() >= until {
                return Ok(Event::Silence);
            }
            let mut buf = [0u8; RX_CHUNK];
            match self.transport.read_spinning(&mut buf, spin_until, until) {
                Ok(n) => self.rx.extend(buf.iter().take(n)),
                Err(TransportError::Timeout) => return Ok(Event::Silence),
                Err(e) => return Err(e.into()),
            }
        }
    }

    /// Checks the board's sequence number: each frame must come after the last
    /// accepted one (a repeat is a duplicate, an earlier one is reordered).
    fn fresh(&mut self, seq: u32) -> bool {
        match self.board_seq {
            Some(last) if !seq_after(seq, last) => false,
            _ => {
                self.board_seq = Some(seq);
                true
            }
        }
    }

    fn reject(&mut self, note: Note) {
        self.stats.frame_errors += 1;
        self.log_rx(false, note);
    }

    fn handshake(&mut self, deadline: Instant) -> Result<BoardSample, LinkError> {
        let nonce = nonce();
        let hello = Frame {
            seq: self.next_seq(),
            msg: Message::Hello {
                nonce,
                version: PROTOCOL_VERSION,
                channels: JOINTS as u8,
            },
        };
        let start = Instant::now();
        self.send(&hello, deadline)?;
        let resend = self.cfg.resend_interval();
        let mut next_resend = start + resend;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(LinkError::Timeout {
                    waited: now - start,
                });
            }
            match self.next_event(None, deadline.min(next_resend))? {
                Event::Silence => {
                    if Instant::now() < deadline {
                        self.send(&hello, deadline)?;
                        next_resend = Instant::now() + resend;
                    }
                }
                Event::Bad(e) => self.reject(Note::Damaged(e)),
                Event::Frame(f) => match f.msg {
                    Message::HelloAck {
                        nonce: n,
                        version,
                        channels,
                        pwm_bits,
                        status: st,
                        tick,
                        counts,
                    } if n == nonce => {
                        self.log_rx(true, Note::Plain);
                        if version != PROTOCOL_VERSION {
                            return Err(LinkError::Handshake(format!(
                                "the boards speak protocol version {version}, this gateway {PROTOCOL_VERSION}"
                            )));
                        }
                        if usize::from(channels) != JOINTS {
                            return Err(LinkError::Handshake(format!(
                                "the boards have {channels} channels, the gateway needs {JOINTS}"
                            )));
                        }
                        if pwm_bits != self.cfg.pwm_bits {
                            return Err(LinkError::Handshake(format!(
                                "the boards use {pwm_bits}-bit PWM codes, the gateway's pwm_bits is {}",
                                self.cfg.pwm_bits
                            )));
                        }
                        if st & status::SAFE != 0 {
                            return Err(LinkError::SafeState);
                        }
                        self.board_seq = Some(f.seq);
                        self.board_pwm_bits = pwm_bits;
                        let sample = BoardSample {
                            counts,
                            tick,
                            status: st,
                            applied: [0; JOINTS],
                        };
                        self.last_sample = Some(sample);
                        return Ok(sample);
                    }
                    Message::Fault { code, detail } => {
                        self.log_rx(true, Note::Plain);
                        if code == fault::VERSION {
                            return Err(LinkError::Handshake(format!(
                                "the boards refused protocol version {PROTOCOL_VERSION} (they speak version {detail})"
                            )));
                        }
                        return Err(LinkError::Fault { code, detail });
                    }
                    // anything else is left over from an earlier session on this line
                    _ => self.log_rx(true, Note::Stale),
                },
            }
        }
    }

    /// Sends the duty codes and waits for the report answering them, at most
    /// `cfg.timeout` in all.
    pub fn exchange(&mut self, duties: [i16; JOINTS]) -> Result<BoardSample, LinkError> {
        let start = Instant::now();
        self.exchange_from(start, duties)
            .map_err(|e| e.since(start))
    }

    fn exchange_from(
        &mut self,
        start: Instant,
        duties: [i16; JOINTS],
    ) -> Result<BoardSample, LinkError> {
        let deadline = start + self.cfg.timeout;
        let cmd = Frame {
            seq: self.next_seq(),
            msg: Message::Pwm { duties },
        };
        self.send(&cmd, deadline)?;
        // a report comes within tens of µs: spin for it rather than sleep
        let spin_until = match self.cfg.endpoint {
            Endpoint::Tcp(_) => Some(Instant::now() + self.cfg.spin),
            Endpoint::Serial { .. } => None,
        };
        let resend = self.cfg.resend_interval();
        let mut next_resend = start + resend;
        let mut resent_after_damage = false;
        loop {
            if Instant::now() >= deadline {
                return Err(LinkError::Timeout {
                    waited: start.elapsed(),
                });
            }
            match self.next_event(spin_until, deadline.min(next_resend))? {
                Event::Silence => {
                    if Instant::now() < deadline {
                        self.stats.resends += 1;
                        self.send(&cmd, deadline)?;
                        next_resend = Instant::now() + resend;
                    }
                }
                Event::Bad(e) => {
                    self.reject(Note::Damaged(e));
                    // the damaged frame may have been our answer: ask again, once
                    if !resent_after_damage {
                        resent_after_damage = true;
                        self.stats.resends += 1;
                        self.send(&cmd, deadline)?;
                        next_resend = Instant::now() + resend;
                    }
                }
                Event::Frame(f) => {
                    if !self.fresh(f.seq) {
                        self.reject(Note::Duplicate);
                        continue;
                    }
                    match f.msg {
                        Message::Report {
                            ack,
                            tick,
                            status: st,
                            counts,
                            applied,
                        } => {
                            if ack == cmd.seq {
                                self.log_rx(true, Note::Plain);
                                if st & status::SAFE != 0 {
                                    return Err(LinkError::SafeState);
                                }
                                self.last_rtt = start.elapsed();
                                self.stats.exchanges += 1;
                                let sample = BoardSample {
                                    counts,
                                    tick,
                                    status: st,
                                    applied,
                                };
                                self.last_sample = Some(sample);
                                return Ok(sample);
                            } else if seq_after(ack, cmd.seq) {
                                self.reject(Note::NeverSent);
                            } else {
                                self.stats.late_replies += 1;
                                self.log_rx(true, Note::Late);
                            }
                        }
                        Message::Heartbeat { status: st, .. } => {
                            self.log_rx(true, Note::Plain);
                            self.stats.heartbeats += 1;
                            if st & status::SAFE != 0 {
                                return Err(LinkError::SafeState);
                            }
                        }
                        Message::Fault { code, detail } => {
                            self.log_rx(true, Note::Plain);
                            return Err(LinkError::Fault { code, detail });
                        }
                        Message::HelloAck { .. } => {
                            self.stats.late_replies += 1;
                            self.log_rx(true, Note::Late);
                        }
                        Message::Hello { .. } | Message::Pwm { .. } => self.reject(Note::WrongWay),
                    }
                }
            }
        }
    }

    /// Sends a heartbeat and waits for the board's, within `cfg.timeout`.
    pub fn heartbeat(&mut self) -> Result<BoardSample, LinkError> {
        let start = Instant::now();
        self.heartbeat_from(start).map_err(|e| e.since(start))
    }

    fn heartbeat_from(&mut self, start: Instant) -> Result<BoardSample, LinkError> {
        let deadline = start + self.cfg.timeout;
        let hb = Frame {
            seq: self.next_seq(),
            msg: Message::Heartbeat {
                status: 0,
                tick: 0,
                applied: [0; JOINTS],
            },
        };
        self.send(&hb, deadline)?;
        loop {
            match self.next_event(None, deadline)? {
                Event::Silence => {
                    return Err(LinkError::Timeout {
                        waited: start.elapsed(),
                    })
                }
                Event::Bad(e) => self.reject(Note::Damaged(e)),
                Event::Frame(f) => {
                    if !self.fresh(f.seq) {
                        self.reject(Note::Duplicate);
                        continue;
                    }
                    self.log_rx(true, Note::Plain);
                    match f.msg {
                        Message::Heartbeat {
                            status: st,
                            tick,
                            applied,
                        } => {
                            self.stats.heartbeats += 1;
                            return Ok(BoardSample {
                                counts: [0; JOINTS],
                                tick,
                                status: st,
                                applied,
                            });
                        }
                        Message::Fault { code, detail } => {
                            return Err(LinkError::Fault { code, detail })
                        }
                        _ => {}
                    }
                }
            }
        }
    }

    /// Where the boards of this link are.
    pub fn endpoint(&self) -> &Endpoint {
        &self.cfg.endpoint
    }
}

impl Drop for Link {
    /// On the way out, command zero current (best effort, never waiting) if
    /// anything was commanded; the board's watchdog covers the case where even
    /// this is lost.
    fn drop(&mut self) {
        if self.stats.exchanges == 0 {
            return;
        }
        let stop = Frame {
            seq: self.next_seq(),
            msg: Message::Pwm {
                duties: [0; JOINTS],
            },
        };
        let wire = encode(&stop);
        if let Some(log) = &mut self.log {
            let inner = wire
                .get(1..wire.len().saturating_sub(1))
                .unwrap_or_default();
            log.record(Direction::Tx, Note::Closing, inner);
        }
        self.transport.write_now(&wire);
    }
}

/// A one-line summary of a frame for logs.
pub fn describe(f: &Frame) -> String {
    match f.msg {
        Message::Hello { nonce, version, .. } => {
            format!("hello seq={} nonce={nonce:08x} version={version}", f.seq)
        }
        Message::HelloAck {
            nonce,
            pwm_bits,
            status,
            counts,
            ..
        } => format!(
            "hello-ack seq={} nonce={nonce:08x} pwm_bits={pwm_bits} status={status:#04x} counts={counts:?}",
            f.seq
        ),
        Message::Pwm { duties } => format!("pwm seq={} duties={duties:?}", f.seq),
        Message::Report {
            ack,
            tick,
            status,
            counts,
            ..
        } => format!(
            "report seq={} ack={ack} tick={tick} status={status:#04x} counts={counts:?}",
            f.seq
        ),
        Message::Heartbeat { status, tick, .. } => {
            format!("heartbeat seq={} status={status:#04x} tick={tick}", f.seq)
        }
        Message::Fault { code, detail } => format!(
            "fault seq={} code={code} ({}) detail={detail}",
            f.seq,
            protocol::fault::describe(code)
        ),
    }
}
