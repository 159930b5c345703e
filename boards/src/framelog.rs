//! The optional frame log: one text line per frame sent or received (including the
//! rejected ones). The real-time path only copies the frame's bytes into a fixed-size
//! record and pushes it into a lock-free single-producer ring ([`rtrb`]): no
//! allocation, no formatting, no lock, no I/O. A writer thread pops the records,
//! decodes and describes the frames and writes the lines. The file is complete once
//! the link is dropped (the writer is joined then). If the writer ever fell
//! [`QUEUE`] records behind, the records that did not fit are counted and the count
//! is the log's last line (a run never waits for the disk).
//!
//! Line format: `<microseconds since the link opened> <tx|rx|rx-rejected> <what> <hex>`,
//! where `<hex>` is the frame's COBS chunk as it travelled (without delimiters).

use crate::protocol::{decode_chunk, hex, FrameError, MAX_ENCODED};
use crate::realtime::Mono;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// Records the ring holds (about 2 s of a 1 kHz link's traffic).
pub const QUEUE: usize = 4096;

/// Bytes of a chunk kept: a whole valid frame; a longer (rejected) chunk is cut.
const KEPT: usize = MAX_ENCODED + 8;

/// How often the writer looks for records.
const WRITER_PERIOD: Duration = Duration::from_millis(2);

/// Which way a frame went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// sent by the gateway
    Tx,
    /// received and accepted
    Rx,
    /// received and rejected
    RxRejected,
}

/// What the log says about a frame beyond its contents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Note {
    /// nothing
    Plain,
    /// a valid answer to an earlier command
    Late,
    /// left over from an earlier session
    Stale,
    /// the zero command sent when the link closes
    Closing,
    /// a board sequence number seen before, or older than the last
    Duplicate,
    /// an acknowledgement of a command never sent
    NeverSent,
    /// a message the boards never send
    WrongWay,
    /// not a frame (the parser's reason)
    Damaged(FrameError),
}

struct Record {
    at: Mono,
    direction: Direction,
    note: Note,
    len: usize,
    bytes: [u8; KEPT],
}

/// A frame log: every frame sent and received, written by a background thread.
pub struct FrameLog {
    origin: Mono,
    queue: Option<rtrb::Producer<Record>>,
    dropped: Arc<AtomicU64>,
    writer: Option<JoinHandle<()>>,
}

/// The text of one record (in the writer thread).
fn line(r: &Record, origin: Mono) -> String {
    let chunk = r.bytes.get(..r.len.min(KEPT)).unwrap_or_default();
    let t = r.at.since(origin).as_micros();
    let described = decode_chunk(chunk).map(|f| crate::link::describe(&f));
    let what = |f: &dyn Fn(&str) -> String| match &described {
        Ok(d) => f(d),
        Err(e) => format!("rejected: {e}"),
    };
    let (dir, what) = match (r.direction, r.note) {
        (_, Note::Damaged(e)) => ("rx-rejected", format!("rejected: {e}")),
        (Direction::Tx, Note::Closing) => ("tx", what(&|d| format!("{d} (closing)"))),
        (Direction::Tx, _) => ("tx", what(&|d| d.to_owned())),
        (Direction::Rx, Note::Late) => ("rx", what(&|d| format!("{d} (late, ignored)"))),
        (Direction::Rx, Note::Stale) => ("rx", what(&|d| format!("{d} (stale, ignored)"))),
        (Direction::Rx, _) => ("rx", what(&|d| d.to_owned())),
        (Direction::RxRejected, Note::Duplicate) => (
            "rx-rejected",
            what(&|d| format!("rejected: {d} duplicated or reordered")),
        ),
        (Direction::RxRejected, Note::NeverSent) => (
            "rx-rejected",
            what(&|d| format!("rejected: {d} answers a command never sent")),
        ),
        (Direction::RxRejected, Note::WrongWay) => (
            "rx-rejected",
            what(&|d| format!("rejected: {d} travels the other way")),
        ),
        (Direction::RxRejected, _) => ("rx-rejected", what(&|d| format!("rejected: {d}"))),
    };
    let cut = if r.len > KEPT {
        format!(" (first {KEPT} of {} bytes)", r.len)
    } else {
        String::new()
    };
    format!("{t} {dir} {what} {}{cut}", hex(chunk))
}

impl FrameLog {
    /// Creates (truncates) `path` and starts the writer; `header` is the first line.
    pub fn create(path: &Path, header: &str) -> Result<Self, String> {
        let file = std::fs::File::create(path)
            .map_err(|e| format!("cannot create the frame log {}: {e}", path.display()))?;
        let origin = Mono::now();
        let (producer, mut consumer) = rtrb::RingBuffer::<Record>::new(QUEUE);
        let dropped = Arc::new(AtomicU64::new(0));
        let lost = dropped.clone();
        let header = header.to_owned();
        let writer = std::thread::Builder::new()
            .name("nhwmm-frame-log".into())
            .spawn(move || {
                let mut out = BufWriter::new(file);
                let _ = writeln!(out, "# {header}");
                let _ = writeln!(out, "# t_us direction what cobs_hex");
                loop {
                    // checked before draining: records pushed before the producer
                    // went away are all popped by the drain that follows
                    let abandoned = consumer.is_abandoned();
                    let mut wrote = false;
                    while let Ok(r) = consumer.pop() {
                        let _ = writeln!(out, "{}", line(&r, origin));
                        wrote = true;
                    }
                    if wrote {
                        let _ = out.flush();
                    }
                    if abandoned {
                        break;
                    }
                    std::thread::sleep(WRITER_PERIOD);
                }
                let n = lost.load(Ordering::Relaxed);
                if n > 0 {
                    let _ = writeln!(
                        out,
                        "# {n} records dropped: the writer fell {QUEUE} records behind"
                    );
                }
                let _ = out.flush();
            })
            .map_err(|e| format!("cannot start the frame-log writer: {e}"))?;
        Ok(Self {
            origin,
            queue: Some(producer),
            dropped,
            writer: Some(writer),
        })
    }

    /// Queues one frame (its COBS chunk as it travelled); never blocks, never
    /// allocates. A full queue drops the record and counts it.
    pub fn record(&mut self, direction: Direction, note: Note, chunk: &[u8]) {
        let Some(queue) = &mut self.queue else { return };
        let mut bytes = [0u8; KEPT];
        let n = chunk.len().min(KEPT);
        if let (Some(dst), Some(src)) = (bytes.get_mut(..n), chunk.get(..n)) {
            dst.copy_from_slice(src);
        }
        let r = Record {
            at: Mono::now(),
            direction,
            note,
            len: chunk.len(),
            bytes,
        };
        if queue.push(r).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// The instant the log's timestamps count from.
    pub fn origin(&self) -> Mono {
        self.origin
    }

    /// Records dropped so far because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

impl Drop for FrameLog {
    fn drop(&mut self) {
        drop(self.queue.take());
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{encode, Frame, Message};

    fn chunk(seq: u32) -> Vec<u8> {
        let wire = encode(&Frame {
            seq,
            msg: Message::Pwm {
                duties: [1, 2, 3, 4],
            },
        });
        wire[1..wire.len() - 1].to_vec()
    }

    #[test]
    fn every_record_reaches_the_file_in_order() {
        let path = std::env::temp_dir().join(format!("nhwmm-framelog-{}", std::process::id()));
        let mut log = FrameLog::create(&path, "test").unwrap();
        let n = 5000u32;
        for i in 0..n {
            log.record(Direction::Tx, Note::Plain, &chunk(i));
            if i % 1000 == 999 {
                // a 1 kHz link sends a frame a millisecond: let the writer keep up
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        log.record(Direction::Tx, Note::Closing, &chunk(n));
        log.record(
            Direction::RxRejected,
            Note::Damaged(FrameError::Crc),
            &[1, 2, 3],
        );
        assert_eq!(log.dropped(), 0);
        drop(log);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<_> = text.lines().filter(|l| !l.starts_with('#')).collect();
        assert_eq!(lines.len() as u32, n + 2);
        for (i, l) in lines.iter().take(n as usize).enumerate() {
            assert!(
                l.contains(&format!(" tx pwm seq={i} duties=[1, 2, 3, 4] ")),
                "{l}"
            );
        }
        assert!(
            lines[n as usize].contains(" (closing) "),
            "{}",
            lines[n as usize]
        );
        assert!(
            lines[n as usize + 1].contains(" rx-rejected rejected: "),
            "{}",
            lines[n as usize + 1]
        );
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_full_queue_drops_and_counts_instead_of_blocking() {
        let path = std::env::temp_dir().join(format!("nhwmm-framelog-full-{}", std::process::id()));
        let mut log = FrameLog::create(&path, "test").unwrap();
        let c = chunk(1);
        for _ in 0..3 * QUEUE {
            log.record(Direction::Tx, Note::Plain, &c);
        }
        let dropped = log.dropped();
        drop(log);
        let text = std::fs::read_to_string(&path).unwrap();
        let written = text.lines().filter(|l| !l.starts_with('#')).count() as u64;
        // every record is either written or counted
        assert_eq!(written + dropped, 3 * QUEUE as u64);
        if dropped > 0 {
            assert!(text.contains(&format!("# {dropped} records dropped")));
        }
    }
}
