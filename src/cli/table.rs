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
    let bytes = csv_bytes(rows).map_err(|e| Error::io(path, std::io::Error::other(e)))?;
    write_file(path, &bytes)
}

/// `rows` as CSV text, the header first (with the first row).
pub fn csv_bytes<R: Serialize>(rows: impl IntoIterator<Item = R>) -> Result<Vec<u8>, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in rows {
        writer.serialize(row)?;
    }
    writer
        .into_inner()
        .map_err(|e| csv::Error::from(std::io::Error::other(e.to_string())))
}
