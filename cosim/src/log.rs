//! The master's logger. rust-fmi forwards every message an FMU logs to the `log`
//! crate (target = instance name, module path `logger`); this logger echoes them to
//! stderr and keeps each instance's last warning or error, so a failed call can say
//! why in its error instead of only "Error".

use log::{Level, LevelFilter, Log, Metadata, Record};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

struct MasterLogger {
    echo: LevelFilter,
}

fn last() -> &'static Mutex<HashMap<String, String>> {
    static LAST: OnceLock<Mutex<HashMap<String, String>>> = OnceLock::new();
    LAST.get_or_init(Default::default)
}

impl Log for MasterLogger {
    fn enabled(&self, metadata: &Metadata) -> bool {
        metadata.level() <= self.echo || metadata.level() <= Level::Warn
    }

    fn log(&self, record: &Record) {
        let from_fmu = record.module_path() == Some("logger");
        let text = if from_fmu {
            unescape(&record.args().to_string())
        } else {
            record.args().to_string()
        };
        if from_fmu && record.level() <= Level::Warn {
            if let Ok(mut map) = last().lock() {
                map.insert(record.target().to_owned(), text.clone());
            }
        }
        if record.level() <= self.echo {
            if from_fmu {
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
    }

    fn flush(&self) {}
}

/// An FMU's message as a person reads it: FMI 2.0 section 2.1.5 has FMUs write a
/// literal `#` as `##` (a single `#` opens a variable reference, which our FMUs do
/// not use).
fn unescape(message: &str) -> String {
    message.replace("##", "#")
}

/// Installs the logger (once per process; later calls only change nothing). `echo`
/// is what reaches stderr; warnings and errors are always kept for [`take_last`].
pub fn init(echo: LevelFilter) {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        let logger = Box::leak(Box::new(MasterLogger { echo }));
        if log::set_logger(logger).is_ok() {
            log::set_max_level(echo.max(LevelFilter::Warn));
        }
    });
}

/// The last warning or error instance `name` logged, removed from the store.
pub fn take_last(name: &str) -> Option<String> {
    last().lock().ok()?.remove(name)
}

#[cfg(test)]
mod tests {
    use super::unescape;

    #[test]
    fn a_doubled_hash_reads_as_one() {
        assert_eq!(
            unescape("real-time overrun ##8 on board##7"),
            "real-time overrun #8 on board#7"
        );
        assert_eq!(unescape("no hash"), "no hash");
    }
}
