//! Writing reports atomically: each file is written to a temporary name in the same folder and
//! renamed over the old one, so a reader never sees half a report.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::html::render_html;
use super::types::Report;

/// Writes `bytes` to `path` atomically.
///
/// # Errors
/// The I/O error, naming nothing but what the OS says.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temporary = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
    }
    std::fs::rename(&temporary, path)
}

/// A report file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("`{}`: {source}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// What the OS said.
    pub source: std::io::Error,
}

/// `value` as pretty JSON with a final newline, for the file at `path`.
///
/// # Errors
/// A [`WriteError`] for `path` when the value cannot be serialized.
pub(super) fn json_bytes(
    path: &Path,
    value: &impl serde::Serialize,
) -> Result<Vec<u8>, WriteError> {
    let mut json = serde_json::to_vec_pretty(value).map_err(|e| WriteError {
        path: path.to_owned(),
        source: std::io::Error::other(e),
    })?;
    json.push(b'\n');
    Ok(json)
}

/// Writes `report.json` and `report.html` into `dir`.
///
/// # Errors
/// The first file that could not be written.
pub fn write_report(dir: &Path, report: &Report) -> Result<(), WriteError> {
    let json_path = dir.join("report.json");
    let json = json_bytes(&json_path, report)?;
    let html_path = dir.join("report.html");
    for (path, bytes) in [
        (json_path, json),
        (html_path, render_html(report).into_bytes()),
    ] {
        write_atomic(&path, &bytes).map_err(|source| WriteError { path, source })?;
    }
    Ok(())
}
