//! Writing reports atomically: each file is written to a temporary name in the same folder and
//! renamed over the old one, so a reader never sees half a report.

use std::io::Write;
use std::path::Path;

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

/// Writes `report.json` and `report.html` into `dir`.
///
/// # Errors
/// The first I/O error.
pub fn write_report(dir: &Path, report: &Report) -> std::io::Result<()> {
    let mut json = serde_json::to_vec_pretty(report).map_err(std::io::Error::other)?;
    json.push(b'\n');
    write_atomic(&dir.join("report.json"), &json)?;
    write_atomic(&dir.join("report.html"), render_html(report).as_bytes())
}
