//! Each model's posterior over the course of a reach: one panel per model,
//! the probability of every target against time, the stopping points marked.

use std::fmt::Write as _;

/// One model's posterior over time: the model's name and `(time s, P(target) per target)`.
pub type PosteriorCurve = (String, Vec<(f64, Vec<f64>)>);

/// Panels of P(target) against time (s) for each model.
pub fn posterior_svg(
    title: &str,
    curves: &[PosteriorCurve],
    stops: &[f64],
    duration: f64,
) -> String {
    let (w, ph, m) = (720.0, 180.0, 50.0);
    let h = 40.0 + curves.len() as f64 * (ph + 30.0) + 20.0;
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}"><rect width="100%" height="100%" fill="white"/><text x="{}" y="22" font-size="13" font-family="sans-serif" text-anchor="middle">{}</text>"#,
        w / 2.0,
        xml_escape(title)
    );
    let duration = duration.max(1e-6);
    for (k, (name, curve)) in curves.iter().enumerate() {
        let top = 40.0 + k as f64 * (ph + 30.0);
        let x = |t: f64| m + t / duration * (w - 2.0 * m);
        let y = |p: f64| top + ph - p * ph;
        let _ = write!(
            s,
            r##"<rect x="{m}" y="{top}" width="{}" height="{ph}" fill="#fbfbf8" stroke="#999"/><text x="{}" y="{}" font-size="12" font-family="sans-serif">{name}: P(target) against time (s); dashed: stopping points</text>"##,
            w - 2.0 * m,
            m,
            top - 5.0
        );
        for p in [0.0, 0.5, 1.0] {
            let _ = write!(
                s,
                r#"<text x="{}" y="{}" font-size="10" font-family="sans-serif" text-anchor="end">{p}</text>"#,
                m - 4.0,
                y(p) + 3.0
            );
        }
        for &f in stops {
            let xs = x(f * duration);
            let _ = write!(
                s,
                r##"<line x1="{xs}" y1="{top}" x2="{xs}" y2="{}" stroke="#555" stroke-dasharray="4 3"/>"##,
                top + ph
            );
        }
        let targets = curve.first().map_or(0, |c| c.1.len());
        // The target most probable at the end is drawn bold.
        let winner = curve.last().map_or(0, |(_, p)| {
            p.iter()
                .enumerate()
                .fold(0, |b, (i, v)| if *v > p[b] { i } else { b })
        });
        for t in 0..targets {
            let pts: Vec<String> = curve
                .iter()
                .map(|(time, p)| format!("{:.1},{:.1}", x(*time), y(p[t])))
                .collect();
            let hue = t * 20;
            let width = if t == winner { 2.5 } else { 1.0 };
            let _ = write!(
                s,
                r#"<polyline points="{}" fill="none" stroke="hsl({hue},65%,45%)" stroke-width="{width}"/>"#,
                pts.join(" ")
            );
        }
        if let Some((time, _)) = curve.last() {
            let _ = write!(
                s,
                r#"<text x="{}" y="{}" font-size="11" font-family="sans-serif">target {} (bold)</text>"#,
                x(*time) - 70.0,
                top + 14.0,
                winner + 1
            );
        }
    }
    s.push_str("</svg>");
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
