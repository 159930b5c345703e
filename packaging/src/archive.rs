//! Deterministic zip archives (the .fmu and .ssp packages): fixed timestamps and
//! permissions, deflate by default, written through a temporary file so a failed
//! run never leaves a half-written package behind.

use crate::error::{Error, Result};
use std::fs::File;
use std::path::Path;
use zip::write::SimpleFileOptions;
use zip::ZipWriter;

/// Options for a regular file entry (0644, deflated, the zip epoch as timestamp).
pub fn file_options() -> SimpleFileOptions {
    SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644)
}

/// Options for a directory or an executable entry (0755).
pub fn dir_options() -> SimpleFileOptions {
    file_options().unix_permissions(0o755)
}

/// Writes the archive that `fill` builds to `path`, through `<path>.partial`.
pub fn write_zip<E: From<Error>>(
    path: &Path,
    fill: impl FnOnce(&mut ZipWriter<File>) -> Result<(), E>,
) -> Result<(), E> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = std::path::PathBuf::from(tmp);
    {
        let file =
            File::create(&tmp).map_err(Error::io(format!("cannot create {}", tmp.display())))?;
        let mut zip = ZipWriter::new(file);
        fill(&mut zip)?;
        zip.finish().map_err(Error::from)?;
    }
    std::fs::rename(&tmp, path)
        .map_err(Error::io(format!(
            "cannot move {} to {}",
            tmp.display(),
            path.display()
        )))
        .map_err(E::from)
}
