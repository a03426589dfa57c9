//! The CLI's own CSV tables: rows as serde structs, the header from the
//! struct's field names, written atomically like every other output.

use std::path::Path;

use serde::Serialize;

use crate::error::Error;
use crate::io::write_file;

/// Writes `rows` to `path` as CSV, the header taken from the row type (so
/// written with the first row: a table with no rows is an empty file).
pub fn write_csv<R: Serialize>(
    path: &Path,
    rows: impl IntoIterator<Item = R>,
) -> Result<(), Error> {
    let failed = |e: csv::Error| Error::io(path, std::io::Error::other(e));
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in rows {
        writer.serialize(row).map_err(failed)?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
    write_file(path, &bytes)
}
