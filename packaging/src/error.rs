//! The packager's errors. Each says what failed; the underlying error, if any, is its
//! [`source`](std::error::Error::source), so that `{:#}` through anyhow in the CLI
//! prints the same chain as before.

/// Why packaging failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or a process could not be created, read, moved or run.
    #[error("{what}")]
    Io {
        /// What was being done, with the path or the command.
        what: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// Writing into an open archive failed.
    #[error(transparent)]
    Write(#[from] std::io::Error),
    /// The zip writer failed.
    #[error(transparent)]
    Zip(#[from] zip::result::ZipError),
    /// A shared object could not be loaded.
    #[error("{what}")]
    Load {
        /// Which library.
        what: String,
        /// The dynamic loader's error.
        #[source]
        source: libloading::Error,
    },
    /// A symbol of a loaded shared object could not be found.
    #[error(transparent)]
    Symbol(#[from] libloading::Error),
    /// A string returned by a shared object is not UTF-8.
    #[error(transparent)]
    Utf8(#[from] std::str::Utf8Error),
    /// A binary is not what it must be (not an ELF shared object, say).
    #[error("{what}")]
    Elf {
        /// What is wrong.
        what: String,
        /// The ELF reader's error.
        #[source]
        source: object::read::Error,
    },
    /// Reading the ELF tables failed.
    #[error(transparent)]
    ElfRead(#[from] object::read::Error),
    /// A modelDescription could not be parsed.
    #[error("{what}")]
    Xml {
        /// What was being read.
        what: String,
        /// The XML reader's error.
        #[source]
        source: quick_xml::DeError,
    },
    /// A JSON document (cargo metadata) could not be parsed.
    #[error("{what}")]
    Json {
        /// What was being read.
        what: String,
        /// The JSON reader's error.
        #[source]
        source: serde_json::Error,
    },
    /// An error of one of several items, named by `what`.
    #[error("{what}")]
    In {
        /// The item (a binary's path).
        what: String,
        /// The item's error.
        #[source]
        source: Box<Error>,
    },
    /// The input is not usable, or a step failed: the message says why.
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// An [`Error::Io`] with what was being done.
    pub fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> Self {
        let what = what.into();
        move |source| Self::Io { what, source }
    }
}

/// The packager's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Returns early with an [`Error::Invalid`] of the formatted message.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::Error::Invalid(format!($($arg)*)))
    };
}
pub(crate) use bail;
