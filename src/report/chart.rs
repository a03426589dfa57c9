//! The pieces the line charts share (experiment summaries, cross-validated
//! fits): a panel per condition with its label, value ticks on the left,
//! the stopping points below, and a legend of line colours.

use std::fmt::Write as _;

/// Line colours, in model order.
pub const COLOURS: [&str; 6] = [
    "#1b6ca8", "#d1495b", "#edae49", "#00798c", "#66a182", "#8d6a9f",
];

/// The colour of line `i`.
pub fn colour(i: usize) -> &'static str {
    COLOURS[i % COLOURS.len()]
}

/// A panel's frame at (`left`, `top`), `width` × `height`, labelled below;
/// `ticks` are (text, y) on its left; `stops` (fractions) are labelled in
/// percent below it at `x(stop)`.
pub fn panel(
    s: &mut String,
    (left, top, width, height): (f64, f64, f64, f64),
    label: &str,
    ticks: &[(String, f64)],
    stops: &[f64],
    x: impl Fn(f64) -> f64,
) {
    let _ = write!(
        s,
        r##"<rect x="{left}" y="{top}" width="{width}" height="{height}" fill="#fbfbf8" stroke="#999"/><text x="{}" y="{}" font-size="12" font-family="sans-serif" text-anchor="middle">{label}</text>"##,
        left + width / 2.0,
        top + height + 32.0
    );
    for (text, y) in ticks {
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="10" font-family="sans-serif" text-anchor="end">{text}</text>"#,
            left - 4.0,
            y + 3.0
        );
    }
    for &stop in stops {
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="10" font-family="sans-serif" text-anchor="middle">{:.0}%</text>"#,
            x(stop),
            top + height + 14.0,
            stop * 100.0
        );
    }
}

/// A legend of `names` in a row from `left`, on the line `bottom` above the figure's bottom edge.
pub fn legend<S: std::fmt::Display>(s: &mut String, names: &[S], left: f64, bottom: f64) {
    for (i, name) in names.iter().enumerate() {
        let lx = left + i as f64 * 150.0;
        let _ = write!(
            s,
            r#"<rect x="{lx}" y="{}" width="14" height="4" fill="{}"/><text x="{}" y="{}" font-size="11" font-family="sans-serif">{name}</text>"#,
            bottom - 22.0,
            colour(i),
            lx + 18.0,
            bottom - 17.0
        );
    }
}
