//! The throughput sweep's picture: steps per second against batch size (log–log),
//! so a user sees where their device saturates.

use svg::Document;
use svg::node::element::{Circle, Line, Polyline, Text};

use crate::bench::Throughput;

/// A log–log chart of `points` (rollouts → steps/s), titled with the adapter.
pub fn sweep_svg(title: &str, points: &[Throughput]) -> String {
    let (w, h, m) = (640.0, 400.0, 60.0);
    let xs: Vec<f64> = points.iter().map(|p| (p.rollouts as f64).log10()).collect();
    let ys: Vec<f64> = points
        .iter()
        .map(|p| p.steps_per_second.max(1.0).log10())
        .collect();
    let (x0, x1) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min).floor(),
        xs.iter().copied().fold(0.0, f64::max).ceil(),
    );
    let (y0, y1) = (
        ys.iter().copied().fold(f64::INFINITY, f64::min).floor(),
        ys.iter().copied().fold(0.0, f64::max).ceil(),
    );
    let sx = |x: f64| m + (x - x0) / (x1 - x0).max(1e-9) * (w - 2.0 * m);
    let sy = |y: f64| h - m - (y - y0) / (y1 - y0).max(1e-9) * (h - 2.0 * m);
    let mut doc = Document::new()
        .set("viewBox", (0, 0, w, h))
        .set("width", w)
        .set("height", h);
    let text = |x: f64, y: f64, s: String, anchor: &str| {
        Text::new(s)
            .set("x", x)
            .set("y", y)
            .set("font-size", 12)
            .set("font-family", "sans-serif")
            .set("text-anchor", anchor.to_string())
    };
    let title: String = title.chars().take(90).collect();
    doc = doc.add(text(w / 2.0, 24.0, title, "middle").set("font-size", 11));
    for d in x0 as i32..=x1 as i32 {
        let x = sx(f64::from(d));
        doc = doc.add(
            Line::new()
                .set("x1", x)
                .set("y1", h - m)
                .set("x2", x)
                .set("y2", m)
                .set("stroke", "#ddd"),
        );
        doc = doc.add(text(x, h - m + 16.0, format!("1e{d}"), "middle"));
    }
    for d in y0 as i32..=y1 as i32 {
        let y = sy(f64::from(d));
        doc = doc.add(
            Line::new()
                .set("x1", m)
                .set("y1", y)
                .set("x2", w - m)
                .set("y2", y)
                .set("stroke", "#ddd"),
        );
        doc = doc.add(text(m - 6.0, y + 4.0, format!("1e{d}"), "end"));
    }
    doc = doc.add(text(
        w / 2.0,
        h - 16.0,
        "rollouts per batch".into(),
        "middle",
    ));
    doc = doc.add(
        text(16.0, h / 2.0, "steps/s".into(), "middle")
            .set("transform", format!("rotate(-90 16 {})", h / 2.0)),
    );
    let pts: Vec<String> = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| format!("{:.1},{:.1}", sx(*x), sy(*y)))
        .collect();
    doc = doc.add(
        Polyline::new()
            .set("points", pts.join(" "))
            .set("fill", "none")
            .set("stroke", "#1f5fa8")
            .set("stroke-width", 2),
    );
    for (x, y) in xs.iter().zip(&ys) {
        doc = doc.add(
            Circle::new()
                .set("cx", sx(*x))
                .set("cy", sy(*y))
                .set("r", 3)
                .set("fill", "#1f5fa8"),
        );
    }
    doc.to_string()
}
