//! What the slaves' FMUs log, without global state in the library.
//!
//! rust-fmi gives every imported FMU its own fixed logger callback, which forwards
//! each message to the `log` crate (target = the instance name, module path
//! `logger`; fmi2OK as Info, fmi2Warning as Warn, fmi2Discard as Trace, fmi2Error
//! and fmi2Fatal as Error). As the `log` crate asks of a library, this crate installs
//! no logger: the application does, and routes the FMUs' records back with
//! [`deliver`] (or installs [`Logger`], which does and echoes to stderr).
//!
//! A message belongs to the call it was logged in: an FMU logs from inside the call
//! that the master made on this thread (FMI 2.0 section 2.1.5), so each slave wraps
//! its FMI calls in [`capture`], which collects on this thread what is delivered
//! meanwhile; a failed call's error carries it ([`crate::Error::Call`]'s `why`). Runs
//! on other threads, with instances of the same name or not, never see each other's
//! messages.

use log::{Level, LevelFilter, Log, Metadata, Record};
use std::cell::RefCell;

thread_local! {
    /// The messages of the call running on this thread (none outside [`capture`]).
    static CAPTURED: RefCell<Option<Vec<String>>> = const { RefCell::new(None) };
}

/// Runs `call` (one FMI call of a slave) and returns its result with the messages the
/// FMU logged meanwhile at a level other than Info (warnings, discards, errors), in
/// order. Nested captures each keep their own messages. Allocates nothing unless a
/// message arrives.
pub fn capture<T>(call: impl FnOnce() -> T) -> (T, Vec<String>) {
    let mut scope = Scope(Some(CAPTURED.with(|c| c.replace(Some(Vec::new())))));
    let result = call();
    (result, scope.end())
}

/// The capture of one call; what was captured around it is put back when it ends,
/// also if the call unwinds.
struct Scope(Option<Option<Vec<String>>>);

impl Scope {
    fn end(&mut self) -> Vec<String> {
        match self.0.take() {
            Some(outer) => CAPTURED.with(|c| c.replace(outer)).unwrap_or_default(),
            None => Vec::new(),
        }
    }
}

impl Drop for Scope {
    fn drop(&mut self) {
        self.end();
    }
}

/// Whether `record` is an FMU's message forwarded by rust-fmi.
pub fn is_from_fmu(record: &Record) -> bool {
    record.module_path() == Some("logger")
}

/// Gives an FMU's record to the slave whose call is running on this thread
/// ([`capture`]); returns whether it was one. For an application's own logger:
/// call it first from [`Log::log`], then show the record as the application likes.
pub fn deliver(record: &Record) -> bool {
    if !is_from_fmu(record) {
        return false;
    }
    if record.level() != Level::Info {
        CAPTURED.with(|c| {
            if let Some(messages) = c.borrow_mut().as_mut() {
                messages.push(unescape(&record.args().to_string()));
            }
        });
    }
    true
}

/// A logger for an application (the `nhwmm` tool, the Python extension): delivers
/// the FMUs' records ([`deliver`]) and echoes every record up to `echo` to stderr.
pub struct Logger {
    echo: LevelFilter,
}

impl Logger {
    /// Echoes records up to `echo` (`LevelFilter::Off`: none).
    pub fn new(echo: LevelFilter) -> Self {
        Self { echo }
    }

    /// Installs it as the process's logger; an application calls this once, at start.
    /// Fails if a logger is installed already.
    pub fn install(self) -> Result<(), log::SetLoggerError> {
        let level = self.echo;
        log::set_boxed_logger(Box::new(self))?;
        log::set_max_level(level);
        Ok(())
    }
}

impl Log for Logger {
    fn enabled(&self, metadata: &Metadata) -> bool {
        metadata.level() <= self.echo
    }

    fn log(&self, record: &Record) {
        // rust-fmi calls `log::logger().log` directly, past the max level: deliver
        // whatever the echo level
        let from_fmu = deliver(record);
        if record.level() > self.echo {
            return;
        }
        if from_fmu {
            let text = unescape(&record.args().to_string());
            eprintln!("[{}] FMU {}: {}", record.level(), record.target(), text);
        } else {
            eprintln!(
                "[{}] {}: {}",
                record.level(),
                record.target(),
                record.args()
            );
        }
    }

    fn flush(&self) {}
}

/// An FMU's message as a person reads it: FMI 2.0 section 2.1.5 has FMUs write a
/// literal `#` as `##` (a single `#` opens a variable reference, which our FMUs do
/// not use).
fn unescape(message: &str) -> String {
    message.replace("##", "#")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmu_record(level: Level, text: &str, f: impl FnOnce(&Record)) {
        f(&Record::builder()
            .args(format_args!("{text}"))
            .level(level)
            .module_path(Some("logger"))
            .target("plant")
            .build());
    }

    #[test]
    fn a_doubled_hash_reads_as_one() {
        assert_eq!(
            unescape("real-time overrun ##8 on board##7"),
            "real-time overrun #8 on board#7"
        );
        assert_eq!(unescape("no hash"), "no hash");
    }

    #[test]
    fn a_call_captures_what_is_delivered_during_it_on_its_thread() {
        let ((), outside) = capture(|| ());
        assert!(outside.is_empty());
        let (inner, outer) = capture(|| {
            fmu_record(Level::Warn, "first ##1", |r| assert!(deliver(r)));
            let ((), inner) = capture(|| fmu_record(Level::Error, "nested", |r| _ = deliver(r)));
            fmu_record(Level::Info, "an OK message is not kept", |r| _ = deliver(r));
            fmu_record(Level::Trace, "discarded", |r| _ = deliver(r));
            // another thread's call is its own
            std::thread::spawn(|| {
                let ((), theirs) =
                    capture(|| fmu_record(Level::Error, "theirs", |r| _ = deliver(r)));
                assert_eq!(theirs, ["theirs"]);
            })
            .join()
            .unwrap();
            inner
        });
        assert_eq!(inner, ["nested"]);
        assert_eq!(outer, ["first #1", "discarded"]);
        // outside a capture a record is delivered to no one
        fmu_record(Level::Error, "lost", |r| assert!(deliver(r)));
        let not_fmu = Record::builder().args(format_args!("x")).build();
        assert!(!deliver(&not_fmu));
    }
}
