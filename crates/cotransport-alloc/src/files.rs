//! Output files written atomically: every file the project writes (reports, tables, figures,
//! scenes) goes through a temporary file in the same folder and a rename, so a failure never
//! leaves a truncated file that looks complete.

use std::io::Write;
use std::path::Path;

use crate::AllocError;

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), AllocError> {
    let fail = |e: std::io::Error| AllocError::Invalid {
        field: path.display().to_string(),
        reason: format!("cannot be written: {e}"),
    };
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    let tmp = path.with_file_name(name);
    let mut f = std::fs::File::create(&tmp).map_err(fail)?;
    f.write_all(bytes)
        .and_then(|_| f.sync_all())
        .map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(fail)
}
