//! The studies' errors. Each says what failed (the path, the variable, the FMU); the
//! underlying error, if any, is its [`source`](std::error::Error::source), so that
//! `{:#}` through anyhow in the CLI prints the whole chain.

/// Why a run, a table, a figure or the report failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or a process could not be created, read, written or started.
    #[error("{what}")]
    Io {
        /// What was being done, with the path or the command.
        what: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An I/O error that needs no more context (writing into an open file, creating
    /// the directory of an output).
    #[error(transparent)]
    Write(#[from] std::io::Error),
    /// A CSV file could not be read.
    #[error("{what}")]
    Csv {
        /// Which file.
        what: String,
        /// The CSV reader's error (it names the line).
        #[source]
        source: csv::Error,
    },
    /// Writing a CSV record failed.
    #[error(transparent)]
    CsvWrite(#[from] csv::Error),
    /// A text that must be a number is not.
    #[error("{what}")]
    Number {
        /// Which text, where.
        what: String,
        /// The parser's error.
        #[source]
        source: std::num::ParseFloatError,
    },
    /// Writing JSON (metrics.json) failed.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The co-simulation failed: loading, setting, stepping an FMU, or its wiring.
    #[error(transparent)]
    Cosim(#[from] nhwmm_cosim::Error),
    /// plotters, png or gif failed while drawing or encoding.
    #[error("plotting failed: {0}")]
    Plot(String),
    /// An error of this crate, with what was being done (`setting NhwmmPlant.x_c0`).
    #[error("{what}")]
    In {
        /// What was being done.
        what: String,
        /// The error.
        #[source]
        source: Box<Error>,
    },
    /// The input is not usable (an unknown case, a bad option, a missing column): the
    /// message says why.
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// An [`Error::Io`] with what was being done.
    pub fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> Self {
        let what = what.into();
        move |source| Self::Io { what, source }
    }

    /// An [`Error::In`]: `source` (anything that converts into an [`Error`]) with what
    /// was being done.
    pub fn context<E: Into<Error>>(what: impl Into<String>) -> impl FnOnce(E) -> Self {
        let what = what.into();
        move |source| Self::In {
            what,
            source: Box::new(source.into()),
        }
    }

    /// An [`Error::Plot`] of a drawing or encoding backend's error.
    pub fn plot(e: impl std::fmt::Display) -> Self {
        Self::Plot(e.to_string())
    }
}

/// The studies' results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Returns early with an [`Error::Invalid`] of the formatted message (exported for the
/// report, nhwmm-report).
#[macro_export]
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::Error::Invalid(format!($($arg)*)))
    };
}
pub use crate::bail;
