//! The optional frame log: one text line per frame sent or received (including the
//! rejected ones), written by a background thread fed through an unbounded
//! channel, so the real-time path never waits for the disk and no frame is lost.
//! The file is complete once the link is dropped (the writer is joined then).
//!
//! Line format: `<microseconds since the link opened> <tx|rx|rx-rejected> <what> <hex>`,
//! where `<hex>` is the frame's COBS chunk as it travelled (without delimiters).

use crate::protocol::hex;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::mpsc::{channel, Sender};
use std::thread::JoinHandle;
use std::time::Instant;

struct Record {
    at: Instant,
    direction: &'static str,
    what: String,
    bytes: Vec<u8>,
}

/// A frame log: every frame sent and received, written by a background thread.
pub struct FrameLog {
    origin: Instant,
    tx: Option<Sender<Record>>,
    writer: Option<JoinHandle<()>>,
}

impl FrameLog {
    /// Creates (truncates) `path` and starts the writer; `header` is the first line.
    pub fn create(path: &Path, header: &str) -> Result<Self, String> {
        let file = std::fs::File::create(path)
            .map_err(|e| format!("cannot create the frame log {}: {e}", path.display()))?;
        let origin = Instant::now();
        let (tx, rx) = channel::<Record>();
        let header = header.to_owned();
        let writer = std::thread::Builder::new()
            .name("nhwmm-frame-log".into())
            .spawn(move || {
                let mut out = BufWriter::new(file);
                let _ = writeln!(out, "# {header}");
                let _ = writeln!(out, "# t_us direction what cobs_hex");
                while let Ok(r) = rx.recv() {
                    let t = r.at.saturating_duration_since(origin).as_micros();
                    let _ = writeln!(out, "{t} {} {} {}", r.direction, r.what, hex(&r.bytes));
                    // flush whenever the queue has drained, so the file stays current
                    if let Ok(more) = rx.try_recv() {
                        let t = more.at.saturating_duration_since(origin).as_micros();
                        let _ = writeln!(
                            out,
                            "{t} {} {} {}",
                            more.direction,
                            more.what,
                            hex(&more.bytes)
                        );
                    } else {
                        let _ = out.flush();
                    }
                }
                let _ = out.flush();
            })
            .map_err(|e| format!("cannot start the frame-log writer: {e}"))?;
        Ok(Self {
            origin,
            tx: Some(tx),
            writer: Some(writer),
        })
    }

    /// Queues one line; never blocks.
    pub fn record(&self, direction: &'static str, what: String, bytes: &[u8]) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(Record {
                at: Instant::now(),
                direction,
                what,
                bytes: bytes.to_vec(),
            });
        }
    }

    /// The instant the log's timestamps count from.
    pub fn origin(&self) -> Instant {
        self.origin
    }
}

impl Drop for FrameLog {
    fn drop(&mut self) {
        drop(self.tx.take());
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_record_reaches_the_file_in_order() {
        let dir = std::env::temp_dir().join(format!("nhwmm-framelog-{}", std::process::id()));
        let log = FrameLog::create(&dir, "test").unwrap();
        for i in 0..5000u32 {
            log.record("tx", format!("n={i}"), &i.to_le_bytes());
        }
        drop(log);
        let text = std::fs::read_to_string(&dir).unwrap();
        let lines: Vec<_> = text.lines().filter(|l| !l.starts_with('#')).collect();
        assert_eq!(lines.len(), 5000);
        for (i, l) in lines.iter().enumerate() {
            assert!(l.contains(&format!(" tx n={i} ")), "{l}");
        }
        let _ = std::fs::remove_file(&dir);
    }
}
