//! What every figure shares: the document and its title, a panel with its
//! ticks and stops, and one look per model — a colour of the Okabe–Ito
//! palette (safe for the common colour-vision deficiencies) together with a
//! dash pattern and a marker, so that two models stay apart in grey print or
//! to a reader who cannot tell the colours apart. Every figure draws through
//! the `svg` crate, which escapes text and attribute values in one place.

use svg::Document;
use svg::node::element::{Circle, Line, Polygon, Polyline, Rectangle, Text};

/// Okabe & Ito's (2008) eight colours, black last.
pub const OKABE_ITO: [&str; 8] = [
    "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000",
];

/// Grey for what is drawn for reference (chance, the diagonal, stops).
pub const REFERENCE: &str = "#777777";

/// A point marker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled triangle, point up.
    Triangle,
    /// A filled diamond.
    Diamond,
    /// An open circle.
    Ring,
}

/// How one series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Look {
    /// Stroke and fill colour.
    pub colour: &'static str,
    /// SVG `stroke-dasharray` (None: solid).
    pub dash: Option<&'static str>,
    /// Marker at every point.
    pub marker: Marker,
}

/// Each of `models` its look: Distance orange, dashed, squares; LinH green,
/// dotted, triangles; ParamH vermillion, dash-dot, diamonds; BodyGen blue,
/// solid, circles (a second window length of BodyGen, or any other model,
/// takes the colours left over, with open circles). The same model looks the
/// same in every figure.
pub fn looks<S: AsRef<str>>(models: &[S]) -> Vec<Look> {
    let spare = [OKABE_ITO[1], OKABE_ITO[6], OKABE_ITO[7], OKABE_ITO[3]];
    let mut spares = spare.iter().cycle();
    let mut bodygen_seen = false;
    models
        .iter()
        .map(|m| {
            let family = m.as_ref().split("-q").next().unwrap_or_default();
            match family {
                "distance" => Look {
                    colour: OKABE_ITO[0],
                    dash: Some("7 4"),
                    marker: Marker::Square,
                },
                "linh" => Look {
                    colour: OKABE_ITO[2],
                    dash: Some("2 3"),
                    marker: Marker::Triangle,
                },
                "paramh" => Look {
                    colour: OKABE_ITO[5],
                    dash: Some("9 3 2 3"),
                    marker: Marker::Diamond,
                },
                "bodygen" if !bodygen_seen => {
                    bodygen_seen = true;
                    Look {
                        colour: OKABE_ITO[4],
                        dash: None,
                        marker: Marker::Circle,
                    }
                }
                _ => Look {
                    colour: spares.next().copied().unwrap_or(OKABE_ITO[7]),
                    dash: None,
                    marker: Marker::Ring,
                },
            }
        })
        .collect()
}

/// The looks of categories that are not models (conditions, say): the
/// palette in order, each with its own marker.
pub fn category_looks(n: usize) -> Vec<Look> {
    let markers = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Diamond,
        Marker::Ring,
    ];
    let colours = [
        OKABE_ITO[4],
        OKABE_ITO[0],
        OKABE_ITO[2],
        OKABE_ITO[5],
        OKABE_ITO[6],
        OKABE_ITO[1],
        OKABE_ITO[7],
        OKABE_ITO[3],
    ];
    (0..n)
        .map(|i| Look {
            colour: colours[i % colours.len()],
            dash: None,
            marker: markers[i % markers.len()],
        })
        .collect()
}

/// A white `width` × `height` figure with `title` centred at the top.
pub fn figure(width: f64, height: f64, title: &str) -> Document {
    Document::new()
        .set("viewBox", (0, 0, width, height))
        .set("width", width)
        .set("height", height)
        .add(
            Rectangle::new()
                .set("width", "100%")
                .set("height", "100%")
                .set("fill", "white"),
        )
        .add(text(width / 2.0, 20.0, title, 13.0, "middle"))
}

/// A label at (`x`, `y`), `size` px, anchored `anchor` (start, middle, end).
pub fn text(x: f64, y: f64, content: impl Into<String>, size: f64, anchor: &str) -> Text {
    Text::new(content)
        .set("x", x)
        .set("y", y)
        .set("font-size", size)
        .set("font-family", "sans-serif")
        .set("text-anchor", anchor)
}

/// A panel's frame at (`left`, `top`), `width` × `height`, labelled below;
/// `ticks` are (text, y) on its left; `stops` (fractions) are labelled in
/// percent below it at `x(stop)`.
pub fn panel(
    mut doc: Document,
    (left, top, width, height): (f64, f64, f64, f64),
    label: &str,
    ticks: &[(String, f64)],
    stops: &[f64],
    x: impl Fn(f64) -> f64,
) -> Document {
    doc = doc
        .add(
            Rectangle::new()
                .set("x", left)
                .set("y", top)
                .set("width", width)
                .set("height", height)
                .set("fill", "#fbfbf8")
                .set("stroke", "#999999"),
        )
        .add(text(
            left + width / 2.0,
            top + height + 32.0,
            label,
            12.0,
            "middle",
        ));
    for (t, y) in ticks {
        doc = doc.add(text(left - 4.0, y + 3.0, t.clone(), 10.0, "end"));
    }
    for &stop in stops {
        doc = doc.add(text(
            x(stop),
            top + height + 14.0,
            format!("{:.0}%", stop * 100.0),
            10.0,
            "middle",
        ));
    }
    doc
}

/// A dashed grey reference line from (x1, y1) to (x2, y2).
pub fn reference_line(x1: f64, y1: f64, x2: f64, y2: f64) -> Line {
    Line::new()
        .set("x1", x1)
        .set("y1", y1)
        .set("x2", x2)
        .set("y2", y2)
        .set("stroke", REFERENCE)
        .set("stroke-dasharray", "4 3")
}

/// `points` joined in `look` (its colour and dash), a marker at each.
pub fn series(mut doc: Document, points: &[(f64, f64)], look: Look) -> Document {
    let joined: Vec<String> = points
        .iter()
        .map(|(x, y)| format!("{x:.1},{y:.1}"))
        .collect();
    let mut line = Polyline::new()
        .set("points", joined.join(" "))
        .set("fill", "none")
        .set("stroke", look.colour)
        .set("stroke-width", 2);
    if let Some(dash) = look.dash {
        line = line.set("stroke-dasharray", dash);
    }
    doc = doc.add(line);
    for &(x, y) in points {
        doc = marker(doc, x, y, look, 3.5);
    }
    doc
}

/// `look`'s marker centred at (x, y), `r` px across half.
pub fn marker(doc: Document, x: f64, y: f64, look: Look, r: f64) -> Document {
    let polygon = |corners: &[(f64, f64)]| {
        let pts: Vec<String> = corners
            .iter()
            .map(|(dx, dy)| format!("{:.1},{:.1}", x + dx * r, y + dy * r))
            .collect();
        Polygon::new()
            .set("points", pts.join(" "))
            .set("fill", look.colour)
    };
    match look.marker {
        Marker::Circle => doc.add(
            Circle::new()
                .set("cx", format!("{x:.1}"))
                .set("cy", format!("{y:.1}"))
                .set("r", r)
                .set("fill", look.colour),
        ),
        Marker::Ring => doc.add(
            Circle::new()
                .set("cx", format!("{x:.1}"))
                .set("cy", format!("{y:.1}"))
                .set("r", r)
                .set("fill", "white")
                .set("stroke", look.colour)
                .set("stroke-width", 1.5),
        ),
        Marker::Square => doc.add(polygon(&[
            (-1.0, -1.0),
            (1.0, -1.0),
            (1.0, 1.0),
            (-1.0, 1.0),
        ])),
        Marker::Triangle => doc.add(polygon(&[(0.0, -1.2), (1.1, 0.9), (-1.1, 0.9)])),
        Marker::Diamond => doc.add(polygon(&[(0.0, -1.3), (1.1, 0.0), (0.0, 1.3), (-1.1, 0.0)])),
    }
}

/// A legend of `names` drawn in `looks`, in a row from `left`, on the line
/// `bottom` above the figure's bottom edge: a stretch of each line with its
/// marker, then the name.
pub fn legend<S: AsRef<str>>(
    mut doc: Document,
    names: &[S],
    looks: &[Look],
    left: f64,
    bottom: f64,
) -> Document {
    for (i, (name, look)) in names.iter().zip(looks).enumerate() {
        let lx = left + i as f64 * 150.0;
        let y = bottom - 20.0;
        doc = series(doc, &[(lx, y), (lx + 24.0, y)], *look);
        doc = doc.add(text(lx + 30.0, y + 4.0, name.as_ref(), 11.0, "start"));
    }
    doc
}

/// A legend of `names` in `looks` as a column of markers at (`left`, `top`).
pub fn marker_legend<S: AsRef<str>>(
    mut doc: Document,
    names: &[S],
    looks: &[Look],
    left: f64,
    top: f64,
) -> Document {
    for (i, (name, look)) in names.iter().zip(looks).enumerate() {
        let y = top + 18.0 * i as f64;
        doc = marker(doc, left, y, *look, 4.0);
        doc = doc.add(text(left + 10.0, y + 4.0, name.as_ref(), 11.0, "start"));
    }
    doc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_model_looks_different_and_the_same_everywhere() {
        let models = ["distance", "linh", "paramh", "bodygen-q10", "bodygen-q6"];
        let all = looks(&models);
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert!(a.colour != b.colour && (a.dash != b.dash || a.marker != b.marker));
            }
        }
        // Another figure with fewer models draws each the same.
        assert_eq!(looks(&["bodygen-q10", "paramh"]), vec![all[3], all[2]]);
    }

    #[test]
    fn text_is_escaped() {
        let doc = figure(100.0, 50.0, "a <b> & \"c\"");
        let s = doc.to_string();
        assert!(s.contains("a &lt;b&gt; &amp;"), "{s}");
        assert!(!s.contains("<b>"), "{s}");
    }
}
