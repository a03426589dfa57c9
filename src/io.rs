//! Writing results: every file the library writes goes through here, so that
//! a killed run never leaves half a file under a final name.

use std::path::Path;

use crate::error::Error;

/// Writes a file atomically (a temporary beside it, then a rename), making
/// its folder first.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}
