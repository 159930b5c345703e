//! The errors of the CLI's library (the SSP packages, `nhwmm docs`). Each says what
//! failed (the path, the FMU, the variable); the underlying error, if any, is its
//! [`source`](std::error::Error::source), so that `{:#}` through anyhow in the binary
//! prints the whole chain.

/// Why an SSP package or docs/model.md could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be opened or read.
    #[error("{what}")]
    Io {
        /// What was being done, with the path.
        what: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An I/O error that needs no more context (reading or writing an open entry).
    #[error(transparent)]
    Write(#[from] std::io::Error),
    /// A zip archive could not be read.
    #[error("{what}")]
    Zip {
        /// Which archive, and what of it.
        what: String,
        /// The zip reader's error.
        #[source]
        source: zip::result::ZipError,
    },
    /// Writing into a zip archive failed.
    #[error(transparent)]
    ZipWrite(#[from] zip::result::ZipError),
    /// The SSD could not be serialized.
    #[error("cannot serialize the SSD")]
    Xml(#[source] quick_xml::SeError),
    /// The packager failed (building, describing, zipping).
    #[error(transparent)]
    Package(#[from] nhwmm_package::Error),
    /// The studies failed (their wiring, a run).
    #[error(transparent)]
    Studies(#[from] nhwmm_studies::Error),
    /// An FMU could not be loaded or lacks a variable.
    #[error(transparent)]
    Cosim(#[from] nhwmm_cosim::Error),
    /// The input is not usable (a missing FMU, a marker, a parameter): the message says
    /// why.
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// An [`Error::Io`] with what was being done.
    pub fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> Self {
        let what = what.into();
        move |source| Self::Io { what, source }
    }

    /// An [`Error::Zip`] with what was being read.
    pub fn zip(what: impl Into<String>) -> impl FnOnce(zip::result::ZipError) -> Self {
        let what = what.into();
        move |source| Self::Zip { what, source }
    }
}

/// The library's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Returns early with an [`Error::Invalid`] of the formatted message.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::Error::Invalid(format!($($arg)*)))
    };
}
pub(crate) use bail;
