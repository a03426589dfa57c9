//! CSV tables through the `csv` crate: one serde row struct per table, so
//! that a table's header and its columns come from the same field list and
//! cannot drift apart. Numbers keep the forms the tables have always had:
//! [`shortest`] for values written in full (Rust's shortest round-trip
//! form, never an exponent), [`fixed6`] and [`fixed4`] for rounded ones.

use std::path::Path;

use serde::{Serialize, Serializer};

use crate::error::Error;
use crate::io::write_file;

/// The CSV text of `rows`, header first. The header comes from the row
/// type's fields, also when there are no rows (from `R::default()`).
pub fn to_csv<R: Serialize + Default>(rows: &[R]) -> Result<String, Error> {
    let bad = |e: csv::Error| Error::Invalid(format!("a table row does not serialise: {e}"));
    let mut writer = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    if rows.is_empty() {
        writer.serialize(R::default()).map_err(bad)?;
    }
    for row in rows {
        writer.serialize(row).map_err(bad)?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|e| Error::Invalid(format!("a table does not write: {e}")))?;
    let mut text = String::from_utf8(bytes)
        .map_err(|e| Error::Invalid(format!("a table is not UTF-8: {e}")))?;
    if rows.is_empty() {
        // Only the header of the default row.
        text.truncate(text.find('\n').map_or(text.len(), |i| i + 1));
    }
    Ok(text)
}

/// Writes `rows` as a CSV table to `path` (atomically).
pub fn write_csv<R: Serialize + Default>(path: &Path, rows: &[R]) -> Result<(), Error> {
    write_file(path, to_csv(rows)?.as_bytes())
}

/// A number in Rust's shortest round-trip form (`{}`: `0.2`, `1`, `0.0000001`).
pub fn shortest<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(x)
}

/// A number to six decimals (`{:.6}`).
pub fn fixed6<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{x:.6}"))
}

/// A number to four decimals (`{:.4}`).
pub fn fixed4<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{x:.4}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default, Serialize)]
    struct Row {
        name: String,
        #[serde(serialize_with = "shortest")]
        whole: f64,
        #[serde(serialize_with = "fixed6")]
        rounded: f64,
    }

    #[test]
    fn header_from_the_fields_numbers_as_before() {
        let rows = [Row {
            name: "a".into(),
            whole: 1.0,
            rounded: 0.25,
        }];
        assert_eq!(
            to_csv(&rows).expect("csv"),
            "name,whole,rounded\na,1,0.250000\n"
        );
        assert_eq!(to_csv::<Row>(&[]).expect("csv"), "name,whole,rounded\n");
        let tiny = [Row {
            name: "b".into(),
            whole: 1e-7,
            rounded: f64::NAN,
        }];
        assert_eq!(
            to_csv(&tiny).expect("csv"),
            "name,whole,rounded\nb,0.0000001,NaN\n"
        );
    }
}
