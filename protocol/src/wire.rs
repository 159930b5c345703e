//! The wire format (see `PROTOCOL.md` sections 1, 2 and 4): messages, their encoding
//! into frames, and a streaming parser that survives any byte sequence. Fixed-size
//! buffers only: nothing here allocates.
//!
//! A frame on the wire is `0x00, COBS(body), 0x00` with
//! `body = type (u8) | seq (u32 LE) | payload | CRC-32C (u32 LE) of type..payload`.
//! Every multi-byte field is little-endian; each message type has one exact length.

use core::fmt;
use core::ops::Deref;

/// Channels of the boards, always in the order right wheel, left wheel, joint 1,
/// joint 2 (the gateway's joints).
pub const CHANNELS: usize = 4;

/// Protocol version carried by the handshake.
pub const PROTOCOL_VERSION: u16 = 1;

/// The CRC of every frame: CRC-32C (Castagnoli, as in iSCSI/ext4/SCTP).
pub const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

/// Bytes of `type | seq` before the payload.
pub const HEADER: usize = 5;
/// Bytes of the CRC after the payload.
pub const TRAILER: usize = 4;
/// The longest body (an encoder report) and its longest COBS encoding.
pub const MAX_BODY: usize = HEADER + 33 + TRAILER;
/// The longest COBS encoding of a body, without the delimiter.
pub const MAX_ENCODED: usize = MAX_BODY + MAX_BODY / 254 + 1;
/// The longest frame on the wire: the longest encoding and its two delimiters.
pub const MAX_WIRE: usize = MAX_ENCODED + 2;

/// Message type codes.
pub mod kind {
    /// [`Message::Hello`]
    pub const HELLO: u8 = 0x01;
    /// [`Message::HelloAck`]
    pub const HELLO_ACK: u8 = 0x02;
    /// [`Message::Pwm`]
    pub const PWM: u8 = 0x10;
    /// [`Message::Report`]
    pub const REPORT: u8 = 0x11;
    /// [`Message::Heartbeat`]
    pub const HEARTBEAT: u8 = 0x20;
    /// [`Message::Fault`]
    pub const FAULT: u8 = 0x30;
}

/// Bits of the board status byte.
pub mod status {
    /// The watchdog has tripped: the amplifiers are held at zero current until the
    /// next handshake.
    pub const SAFE: u8 = 0x01;
    /// A session is open (a handshake was made) and PWM commands are accepted.
    pub const SESSION: u8 = 0x02;
}

/// Fault codes (unknown codes are still delivered, for forward compatibility).
pub mod fault {
    /// No PWM command for longer than the watchdog timeout; detail = ms since the last one.
    pub const WATCHDOG: u8 = 1;
    /// The handshake's protocol version is not supported; detail = the board's version.
    pub const VERSION: u8 = 2;
    /// A PWM command with a code outside `+-N`; detail = the channel.
    pub const BAD_COMMAND: u8 = 3;
    /// The board's model failed (emulator physics); detail = 0.
    pub const PHYSICS: u8 = 4;
    /// A PWM command before any handshake; detail = 0.
    pub const NO_SESSION: u8 = 5;

    /// A human-readable name of a fault code.
    pub fn describe(code: u8) -> &'static str {
        match code {
            WATCHDOG => "watchdog: PWM commands stopped, motors held at zero current",
            VERSION => "protocol version not supported",
            BAD_COMMAND => "PWM code out of range",
            PHYSICS => "board model failure",
            NO_SESSION => "PWM command before the handshake",
            _ => "unknown fault code",
        }
    }
}

/// One message of the protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Message {
    /// gateway -> board: opens a session. `nonce` is echoed so a stale answer of an
    /// earlier session on the same line is not taken for this one.
    Hello {
        /// echoed by the answer
        nonce: u32,
        /// the protocol version the gateway speaks
        version: u16,
        /// the number of channels the gateway drives
        channels: u8,
    },
    /// board -> gateway: accepts a session and says what it is.
    HelloAck {
        /// the hello's nonce
        nonce: u32,
        /// the protocol version the board speaks
        version: u16,
        /// the number of channels the board has
        channels: u8,
        /// the board's PWM resolution, bits
        pwm_bits: u8,
        /// the board status byte ([`status`])
        status: u8,
        /// board time, in board ticks
        tick: u32,
        /// the encoder counts
        counts: [i32; CHANNELS],
    },
    /// gateway -> board: the duty codes to apply now (feeds the watchdog).
    Pwm {
        /// the signed duty codes, one per joint
        duties: [i16; CHANNELS],
    },
    /// board -> gateway: the answer to the PWM command `ack`: the counters, sampled
    /// when the command was applied, at board time `tick`.
    Report {
        /// the sequence number of the PWM command answered
        ack: u32,
        /// board time, in board ticks
        tick: u32,
        /// the board status byte ([`status`])
        status: u8,
        /// the encoder counts
        counts: [i32; CHANNELS],
        /// the duty codes applied
        applied: [i16; CHANNELS],
    },
    /// either way: liveness. A board answers a gateway's heartbeat with its own.
    Heartbeat {
        /// the board status byte ([`status`])
        status: u8,
        /// board time, in board ticks
        tick: u32,
        /// the duty codes applied
        applied: [i16; CHANNELS],
    },
    /// either way: something is wrong; see [`fault`].
    Fault {
        /// the fault code ([`fault`])
        code: u8,
        /// what the fault code says it carries
        detail: u32,
    },
}

/// A message with its sender's sequence number (one counter per sender, +1 per
/// frame sent, wrapping).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// the sender's sequence number
    pub seq: u32,
    /// the message
    pub msg: Message,
}

/// Why a chunk of bytes between two delimiters is not a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameError {
    /// more than [`MAX_ENCODED`] bytes without a delimiter
    Oversize,
    /// not valid COBS
    Cobs,
    /// shorter than a header and a CRC
    TooShort(usize),
    /// checksum mismatch
    Crc,
    /// a message type this protocol does not have
    UnknownType(u8),
    /// the right type with the wrong length
    Length {
        /// the message type
        kind: u8,
        /// the payload length found
        len: usize,
    },
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Oversize => write!(f, "more than {MAX_ENCODED} bytes without a delimiter"),
            Self::Cobs => write!(f, "invalid COBS encoding"),
            Self::TooShort(n) => write!(f, "{n} bytes: too short for a frame"),
            Self::Crc => write!(f, "CRC mismatch"),
            Self::UnknownType(t) => write!(f, "unknown message type 0x{t:02x}"),
            Self::Length { kind, len } => {
                write!(f, "message type 0x{kind:02x} with a {len}-byte payload")
            }
        }
    }
}

impl Message {
    /// The message's type code ([`kind`]).
    pub fn kind(&self) -> u8 {
        match self {
            Self::Hello { .. } => kind::HELLO,
            Self::HelloAck { .. } => kind::HELLO_ACK,
            Self::Pwm { .. } => kind::PWM,
            Self::Report { .. } => kind::REPORT,
            Self::Heartbeat { .. } => kind::HEARTBEAT,
            Self::Fault { .. } => kind::FAULT,
        }
    }

    /// The message's name, for logs.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Hello { .. } => "hello",
            Self::HelloAck { .. } => "hello-ack",
            Self::Pwm { .. } => "pwm",
            Self::Report { .. } => "report",
            Self::Heartbeat { .. } => "heartbeat",
            Self::Fault { .. } => "fault",
        }
    }

    fn write_payload(&self, out: &mut Body) {
        match *self {
            Self::Hello {
                nonce,
                version,
                channels,
            } => {
                out.extend_from_slice(&nonce.to_le_bytes());
                out.extend_from_slice(&version.to_le_bytes());
                out.push(channels);
            }
            Self::HelloAck {
                nonce,
                version,
                channels,
                pwm_bits,
                status,
                tick,
                counts,
            } => {
                out.extend_from_slice(&nonce.to_le_bytes());
                out.extend_from_slice(&version.to_le_bytes());
                out.extend_from_slice(&[channels, pwm_bits, status]);
                out.extend_from_slice(&tick.to_le_bytes());
                counts
                    .iter()
                    .for_each(|c| out.extend_from_slice(&c.to_le_bytes()));
            }
            Self::Pwm { duties } => duties
                .iter()
                .for_each(|d| out.extend_from_slice(&d.to_le_bytes())),
            Self::Report {
                ack,
                tick,
                status,
                counts,
                applied,
            } => {
                out.extend_from_slice(&ack.to_le_bytes());
                out.extend_from_slice(&tick.to_le_bytes());
                out.push(status);
                counts
                    .iter()
                    .for_each(|c| out.extend_from_slice(&c.to_le_bytes()));
                applied
                    .iter()
                    .for_each(|d| out.extend_from_slice(&d.to_le_bytes()));
            }
            Self::Heartbeat {
                status,
                tick,
                applied,
            } => {
                out.push(status);
                out.extend_from_slice(&tick.to_le_bytes());
                applied
                    .iter()
                    .for_each(|d| out.extend_from_slice(&d.to_le_bytes()));
            }
            Self::Fault { code, detail } => {
                out.push(code);
                out.extend_from_slice(&detail.to_le_bytes());
            }
        }
    }

    fn read_payload(kind: u8, p: &[u8]) -> Result<Self, FrameError> {
        let want = match kind {
            kind::HELLO => 7,
            kind::HELLO_ACK => 29,
            kind::PWM => 8,
            kind::REPORT => 33,
            kind::HEARTBEAT => 13,
            kind::FAULT => 5,
            other => return Err(FrameError::UnknownType(other)),
        };
        if p.len() != want {
            return Err(FrameError::Length { kind, len: p.len() });
        }
        let mut r = Reader(p);
        Ok(match kind {
            kind::HELLO => Self::Hello {
                nonce: r.u32(),
                version: r.u16(),
                channels: r.u8(),
            },
            kind::HELLO_ACK => Self::HelloAck {
                nonce: r.u32(),
                version: r.u16(),
                channels: r.u8(),
                pwm_bits: r.u8(),
                status: r.u8(),
                tick: r.u32(),
                counts: [r.i32(), r.i32(), r.i32(), r.i32()],
            },
            kind::PWM => Self::Pwm {
                duties: [r.i16(), r.i16(), r.i16(), r.i16()],
            },
            kind::REPORT => Self::Report {
                ack: r.u32(),
                tick: r.u32(),
                status: r.u8(),
                counts: [r.i32(), r.i32(), r.i32(), r.i32()],
                applied: [r.i16(), r.i16(), r.i16(), r.i16()],
            },
            kind::HEARTBEAT => Self::Heartbeat {
                status: r.u8(),
                tick: r.u32(),
                applied: [r.i16(), r.i16(), r.i16(), r.i16()],
            },
            _ => Self::Fault {
                code: r.u8(),
                detail: r.u32(),
            },
        })
    }
}

/// Little-endian reads from a slice whose length was checked; a short read gives
/// zeros rather than a panic (unreachable after the length check).
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        if let Some((head, tail)) = self.0.split_at_checked(N) {
            out.copy_from_slice(head);
            self.0 = tail;
        }
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn i16(&mut self) -> i16 {
        i16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
}

/// Up to `N` bytes in a fixed array (no allocation): a frame body ([`Body`]) or a
/// frame as it goes on the wire ([`Wire`]). The bytes are the slice it derefs to.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Bytes<const N: usize> {
    buf: [u8; N],
    len: usize,
}

/// A frame body: `type | seq | payload | CRC`.
pub type Body = Bytes<MAX_BODY>;
/// A frame on the wire: `0x00, COBS(body), 0x00`.
pub type Wire = Bytes<MAX_WIRE>;

impl<const N: usize> Bytes<N> {
    /// No bytes.
    pub const fn new() -> Self {
        Self {
            buf: [0; N],
            len: 0,
        }
    }

    /// Appends `bytes`; what does not fit is dropped (never the case for the
    /// messages of this protocol, whose lengths are fixed).
    fn extend_from_slice(&mut self, bytes: &[u8]) {
        let end = (self.len + bytes.len()).min(N);
        let n = end - self.len;
        if let (Some(dst), Some(src)) = (self.buf.get_mut(self.len..end), bytes.get(..n)) {
            dst.copy_from_slice(src);
            self.len = end;
        }
    }

    fn push(&mut self, byte: u8) {
        self.extend_from_slice(&[byte]);
    }
}

impl<const N: usize> Default for Bytes<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Deref for Bytes<N> {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or_default()
    }
}

impl<const N: usize> AsRef<[u8]> for Bytes<N> {
    fn as_ref(&self) -> &[u8] {
        self
    }
}

impl<const N: usize> fmt::Debug for Bytes<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", Hex(self))
    }
}

/// The body of a frame: `type | seq | payload | CRC`.
pub fn body(frame: &Frame) -> Body {
    let mut out = Body::new();
    out.push(frame.msg.kind());
    out.extend_from_slice(&frame.seq.to_le_bytes());
    frame.msg.write_payload(&mut out);
    let crc = CRC.checksum(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// The bytes of a frame on the wire: `0x00, COBS(body), 0x00`. The leading
/// delimiter ends whatever partial frame line noise left in the receiver, so a
/// good frame is never glued to garbage.
pub fn encode(frame: &Frame) -> Wire {
    let body = body(frame);
    // the buffer is zeroed: both delimiters are in place once the length is set
    let mut out = Wire::new();
    let inner = out.buf.get_mut(1..MAX_WIRE - 1).unwrap_or_default();
    let n = cobs::try_encode(&body, inner).unwrap_or(0);
    out.len = n + 2;
    out
}

/// Parses the body of one frame (after COBS decoding).
pub fn parse_body(body: &[u8]) -> Result<Frame, FrameError> {
    let Some(split) = body.len().checked_sub(TRAILER).filter(|n| *n >= HEADER) else {
        return Err(FrameError::TooShort(body.len()));
    };
    let (data, crc) = body.split_at(split);
    if CRC.checksum(data) != u32::from_le_bytes(Reader(crc).take()) {
        return Err(FrameError::Crc);
    }
    let (header, payload) = data.split_at(HEADER);
    let mut r = Reader(header);
    let kind = r.u8();
    let seq = r.u32();
    let msg = Message::read_payload(kind, payload)?;
    Ok(Frame { seq, msg })
}

/// Decodes one COBS chunk (the bytes between two delimiters) into a frame.
pub fn decode_chunk(chunk: &[u8]) -> Result<Frame, FrameError> {
    if chunk.len() > MAX_ENCODED {
        return Err(FrameError::Oversize);
    }
    let mut body = [0u8; MAX_ENCODED];
    let n = cobs::decode(chunk, &mut body).map_err(|_| FrameError::Cobs)?;
    parse_body(body.get(..n).ok_or(FrameError::Cobs)?)
}

/// A streaming frame parser: feed it bytes as they arrive, one at a time; at every
/// delimiter it yields the frame or the reason the chunk is not one. Empty chunks
/// (the `00 00` between two frames) are not reported. Memory is fixed (two chunks
/// of [`MAX_ENCODED`] bytes, no allocation): a chunk growing past [`MAX_ENCODED`]
/// is dropped and reported once, at its delimiter, as [`FrameError::Oversize`];
/// the parser is back in step at the next delimiter whatever came before.
#[derive(Debug, Clone)]
pub struct Deframer {
    buf: [u8; MAX_ENCODED],
    len: usize,
    last: [u8; MAX_ENCODED],
    last_len: usize,
    oversize: bool,
}

impl Default for Deframer {
    fn default() -> Self {
        Self {
            buf: [0; MAX_ENCODED],
            len: 0,
            last: [0; MAX_ENCODED],
            last_len: 0,
            oversize: false,
        }
    }
}

impl Deframer {
    /// A parser with nothing buffered.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes one byte; at a delimiter, returns the frame (or why it is none) that ended.
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame, FrameError>> {
        if byte != 0 {
            match self.buf.get_mut(self.len) {
                Some(slot) => {
                    *slot = byte;
                    self.len += 1;
                }
                None => {
                    self.oversize = true;
                    self.len = 0;
                }
            }
            return None;
        }
        core::mem::swap(&mut self.buf, &mut self.last);
        self.last_len = core::mem::take(&mut self.len);
        if core::mem::take(&mut self.oversize) {
            self.last_len = 0;
            return Some(Err(FrameError::Oversize));
        }
        if self.last_len == 0 {
            return None;
        }
        Some(decode_chunk(self.last_chunk()))
    }

    /// The bytes of the chunk behind the last reported result (for frame logs;
    /// empty after an oversize chunk).
    pub fn last_chunk(&self) -> &[u8] {
        self.last.get(..self.last_len).unwrap_or_default()
    }

    /// Bytes of an unfinished chunk (they belong to the next frame).
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Forgets an unfinished chunk.
    pub fn clear(&mut self) {
        self.len = 0;
        self.oversize = false;
    }

    /// Every result in `bytes`, in order, as an iterator (it borrows the parser;
    /// bytes after the last delimiter stay pending).
    pub fn feed<'a>(
        &'a mut self,
        bytes: &'a [u8],
    ) -> impl Iterator<Item = Result<Frame, FrameError>> + 'a {
        bytes.iter().filter_map(move |b| self.push(*b))
    }
}

/// Serial-number order of 32-bit sequence numbers (RFC 1982): whether `a` comes
/// after `b`, i.e. `a - b` (mod 2^32) lies in `1..2^31`.
pub fn seq_after(a: u32, b: u32) -> bool {
    let d = a.wrapping_sub(b);
    d != 0 && d < 0x8000_0000
}

/// Lower-case hex of bytes, as `Display` (for frame logs and messages; no
/// allocation: `format!("{}", Hex(bytes))` where a `String` is wanted).
#[derive(Clone, Copy)]
pub struct Hex<'a>(pub &'a [u8]);

impl fmt::Display for Hex<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.iter().try_for_each(|b| write!(f, "{b:02x}"))
    }
}

impl core::error::Error for FrameError {}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    fn all(d: &mut Deframer, bytes: &[u8]) -> Vec<Result<Frame, FrameError>> {
        d.feed(bytes).collect()
    }

    pub(crate) fn samples() -> Vec<Frame> {
        let msgs = [
            Message::Hello {
                nonce: 0xdead_beef,
                version: PROTOCOL_VERSION,
                channels: 4,
            },
            Message::HelloAck {
                nonce: 7,
                version: 1,
                channels: 4,
                pwm_bits: 11,
                status: status::SESSION,
                tick: 99,
                counts: [0, -1, i32::MAX, i32::MIN],
            },
            Message::Pwm {
                duties: [1023, -1023, 0, 1],
            },
            Message::Report {
                ack: 42,
                tick: u32::MAX,
                status: 0,
                counts: [1, 2, 3, -4],
                applied: [0, 0, -7, 7],
            },
            Message::Heartbeat {
                status: status::SAFE,
                tick: 5,
                applied: [0; 4],
            },
            Message::Fault {
                code: fault::WATCHDOG,
                detail: 150,
            },
        ];
        msgs.iter()
            .enumerate()
            .map(|(i, m)| Frame {
                seq: (u32::MAX - 2).wrapping_add(i as u32),
                msg: *m,
            })
            .collect()
    }

    #[test]
    fn every_message_round_trips() {
        let mut d = Deframer::new();
        for f in samples() {
            let wire = encode(&f);
            assert_eq!(wire.first(), Some(&0));
            assert_eq!(wire.last(), Some(&0));
            assert!(!wire[1..wire.len() - 1].contains(&0));
            assert!(wire.len() <= MAX_ENCODED + 2);
            assert_eq!(all(&mut d, &wire), vec![Ok(f)]);
        }
    }

    #[test]
    fn body_layout_is_as_documented() {
        let f = Frame {
            seq: 0x0102_0304,
            msg: Message::Pwm {
                duties: [1, -1, 0x1234, 0],
            },
        };
        let b = body(&f);
        assert_eq!(
            &b[..13],
            &[0x10, 4, 3, 2, 1, 1, 0, 0xff, 0xff, 0x34, 0x12, 0, 0]
        );
        let crc = CRC.checksum(&b[..13]);
        assert_eq!(&b[13..], &crc.to_le_bytes());
        // CRC-32C check value
        assert_eq!(CRC.checksum(b"123456789"), 0xe306_9283);
    }

    #[test]
    fn rejects_each_kind_of_bad_chunk() {
        let good = body(&samples()[2]);
        let mut flipped = good.to_vec();
        flipped[6] ^= 0x10;
        assert_eq!(parse_body(&flipped), Err(FrameError::Crc));
        assert_eq!(parse_body(&good[..8]), Err(FrameError::TooShort(8)));
        // right CRC, unknown type / wrong length
        let with_crc = |mut data: Vec<u8>| {
            let c = CRC.checksum(&data);
            data.extend_from_slice(&c.to_le_bytes());
            data
        };
        assert_eq!(
            parse_body(&with_crc(vec![0x7f, 0, 0, 0, 0, 1, 2])),
            Err(FrameError::UnknownType(0x7f))
        );
        assert_eq!(
            parse_body(&with_crc(vec![kind::PWM, 0, 0, 0, 0, 1, 2])),
            Err(FrameError::Length {
                kind: kind::PWM,
                len: 2
            })
        );
        let mut d = Deframer::new();
        let mut long = vec![0u8];
        long.extend(std::iter::repeat_n(7u8, 3 * MAX_ENCODED));
        long.push(0);
        assert_eq!(all(&mut d, &long), vec![Err(FrameError::Oversize)]);
        // and is in step right after
        assert_eq!(all(&mut d, &encode(&samples()[0])), vec![Ok(samples()[0])]);
    }

    #[test]
    fn truncated_frame_does_not_swallow_the_next() {
        let a = encode(&samples()[3]);
        let b = encode(&samples()[4]);
        let mut stream = a[..a.len() / 2].to_vec(); // no trailing delimiter
        stream.extend_from_slice(&b);
        let got = all(&mut Deframer::new(), &stream);
        assert_eq!(got.len(), 2);
        assert!(got[0].is_err());
        assert_eq!(got[1], Ok(samples()[4]));
    }

    /// Syndromes of single-bit errors in a body of the longest length: data bits,
    /// then the 32 bits of the CRC field. An error pattern goes undetected exactly
    /// when the XOR of its syndromes is zero.
    pub(crate) fn syndromes() -> Vec<u32> {
        let n = MAX_BODY - TRAILER;
        let zero = vec![0u8; n];
        let base = CRC.checksum(&zero);
        let mut syn: Vec<u32> = (0..n * 8)
            .map(|i| {
                let mut d = zero.clone();
                d[i / 8] ^= 1 << (i % 8);
                CRC.checksum(&d) ^ base
            })
            .collect();
        syn.extend((0..32).map(|b| 1u32 << b));
        syn
    }

    #[test]
    fn crc_detects_every_error_of_up_to_four_bits_in_the_longest_body() {
        use std::collections::{HashMap, HashSet};
        let syn = syndromes();
        let singles: HashSet<u32> = syn.iter().copied().collect();
        assert!(!singles.contains(&0), "a 1-bit error undetected");
        assert_eq!(singles.len(), syn.len(), "a 2-bit error undetected");
        let mut pairs: HashMap<u32, (usize, usize)> = HashMap::new();
        for i in 0..syn.len() {
            for j in i + 1..syn.len() {
                let x = syn[i] ^ syn[j];
                assert!(!singles.contains(&x), "a 3-bit error undetected");
                // two pairs sharing an index would mean two equal singles (excluded above)
                assert!(
                    pairs.insert(x, (i, j)).is_none(),
                    "a 4-bit error undetected"
                );
            }
        }
    }

    /// Weight 5: no XOR of three syndromes is that of a pair (6.3 million triples
    /// against 56 thousand pairs, found through a bitmap of the pairs' low 24 bits
    /// and a binary search among the sorted pairs: a fraction of a second).
    #[test]
    fn crc_detects_every_error_of_five_bits_in_the_longest_body() {
        let syn = syndromes();
        let mut pairs: Vec<(u32, usize, usize)> = Vec::new();
        for i in 0..syn.len() {
            for j in i + 1..syn.len() {
                pairs.push((syn[i] ^ syn[j], i, j));
            }
        }
        pairs.sort_unstable();
        let keys: Vec<u32> = pairs.iter().map(|p| p.0).collect();
        const LOW: u32 = (1 << 24) - 1;
        let mut seen = vec![0u64; (LOW as usize + 1) / 64];
        for &x in &keys {
            seen[(x & LOW) as usize / 64] |= 1 << (x & 63);
        }
        for i in 0..syn.len() {
            for j in i + 1..syn.len() {
                let ij = syn[i] ^ syn[j];
                for (k, &sk) in syn.iter().enumerate().skip(j + 1) {
                    let x = ij ^ sk;
                    if seen[(x & LOW) as usize / 64] & (1 << (x & 63)) == 0 {
                        continue;
                    }
                    if let Ok(n) = keys.binary_search(&x) {
                        let (_, a, b) = pairs[n];
                        // pairs are unique (4-bit test), so an overlap means a lower weight
                        assert!(
                            [a, b].iter().any(|p| [i, j, k].contains(p)),
                            "a 5-bit error undetected: {i} {j} {k} {a} {b}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn sequence_numbers_compare_across_the_wrap() {
        assert!(seq_after(1, 0));
        assert!(seq_after(0, u32::MAX));
        assert!(seq_after(5, u32::MAX - 5));
        assert!(!seq_after(0, 0));
        assert!(!seq_after(0, 1));
        assert!(!seq_after(u32::MAX, 0));
        assert!(seq_after(0x7fff_ffff, 0));
        assert!(!seq_after(0x8000_0000, 0));
    }
}
