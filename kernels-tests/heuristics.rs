//! The heuristics' building blocks against numpy and scipy: the 3-D line fit
//! (SVD), the per-axis parabola (polyfit) and the point-to-curve distance
//! (minimize_scalar). References by `kernels-tests/oracle/make_heuristics_reference.py`.

use bodygen::heuristics::{fit_line, fit_parabola};
use glam::DVec3;

#[derive(serde::Deserialize)]
struct Case {
    times: Vec<f64>,
    points: Vec<[f64; 3]>,
    centroid: [f64; 3],
    direction: [f64; 3],
    parabola: [[f64; 3]; 3],
    horizon: f64,
    targets: Vec<[f64; 3]>,
    distances: Vec<f64>,
}

#[derive(serde::Deserialize)]
struct Reference {
    cases: Vec<Case>,
}

#[test]
fn line_parabola_and_curve_distance_match_numpy_and_scipy() {
    let reference: Reference =
        serde_json::from_str(include_str!("oracle/heuristics_reference.json")).expect("json");
    for (i, c) in reference.cases.iter().enumerate() {
        let pts: Vec<DVec3> = c.points.iter().map(|p| DVec3::from_array(*p)).collect();
        let ray = fit_line(&pts).expect("line");
        let dir = DVec3::from_array(c.direction);
        assert!(
            (ray.direction - dir).length() < 1e-8,
            "case {i}: direction {} vs {dir}",
            ray.direction
        );
        // The ray starts on the fitted line: its offset from numpy's centroid is along the direction.
        let off = ray.origin - DVec3::from_array(c.centroid);
        assert!(
            (off - dir * off.dot(dir)).length() < 1e-9,
            "case {i}: origin off the line"
        );
        let fit = fit_parabola(&pts, &c.times).expect("parabola");
        for (k, got) in [fit.a, fit.b, fit.c].iter().enumerate() {
            let want = DVec3::from_array(c.parabola[k]);
            assert!(
                (*got - want).length() < 1e-7 * want.length().max(1.0),
                "case {i}: coefficient {k}: {got} vs {want}"
            );
        }
        for (g, want) in c.targets.iter().zip(&c.distances) {
            let got = fit.distance(DVec3::from_array(*g), c.horizon);
            assert!(
                (got - want).abs() < 1e-7,
                "case {i}: distance {got} vs scipy {want}"
            );
        }
    }
}
