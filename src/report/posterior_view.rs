//! Each model's posterior over the course of a reach: one panel per model,
//! the probability of every target against time, the stopping points marked.
//! The target the model favours at the end is drawn bold in the model's
//! colour, the others thin and grey, so the panel reads at a glance.

use svg::node::element::{Polyline, Rectangle};

use super::chart;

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
    let names: Vec<&str> = curves.iter().map(|c| c.0.as_str()).collect();
    let looks = chart::looks(&names);
    let mut doc = chart::figure(w, h, title);
    let duration = duration.max(1e-6);
    for (k, ((name, curve), look)) in curves.iter().zip(&looks).enumerate() {
        let top = 40.0 + k as f64 * (ph + 30.0);
        let x = |t: f64| m + t / duration * (w - 2.0 * m);
        let y = |p: f64| top + ph - p * ph;
        doc = doc
            .add(
                Rectangle::new()
                    .set("x", m)
                    .set("y", top)
                    .set("width", w - 2.0 * m)
                    .set("height", ph)
                    .set("fill", "#fbfbf8")
                    .set("stroke", "#999999"),
            )
            .add(chart::text(
                m,
                top - 5.0,
                format!("{name}: P(target) against time (s); dashed: stopping points"),
                12.0,
                "start",
            ));
        for p in [0.0, 0.5, 1.0] {
            doc = doc.add(chart::text(
                m - 4.0,
                y(p) + 3.0,
                format!("{p}"),
                10.0,
                "end",
            ));
        }
        for &f in stops {
            let xs = x(f * duration);
            doc = doc.add(chart::reference_line(xs, top, xs, top + ph));
        }
        let targets = curve.first().map_or(0, |c| c.1.len());
        let winner = curve.last().map_or(0, |(_, p)| {
            p.iter()
                .enumerate()
                .fold(0, |b, (i, v)| if *v > p[b] { i } else { b })
        });
        // The others first, so the favoured target lies on top.
        for t in (0..targets).filter(|&t| t != winner).chain([winner]) {
            let pts: Vec<String> = curve
                .iter()
                .map(|(time, p)| format!("{:.1},{:.1}", x(*time), y(p[t])))
                .collect();
            let (stroke, width) = if t == winner {
                (look.colour, 2.5)
            } else {
                ("#bbbbbb", 1.0)
            };
            let mut line = Polyline::new()
                .set("points", pts.join(" "))
                .set("fill", "none")
                .set("stroke", stroke)
                .set("stroke-width", width);
            if let (true, Some(dash)) = (t == winner, look.dash) {
                line = line.set("stroke-dasharray", dash);
            }
            doc = doc.add(line);
        }
        if let Some((time, _)) = curve.last() {
            doc = doc.add(chart::text(
                x(*time) - 70.0,
                top + 14.0,
                format!("target {} (bold)", winner + 1),
                11.0,
                "start",
            ));
        }
    }
    doc.to_string()
}
