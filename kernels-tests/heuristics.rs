//! The heuristics: their building blocks against numpy and scipy (the 3-D
//! line fit (SVD), the per-axis parabola (polyfit) and the point-to-curve
//! distance (minimize_scalar); references by
//! `kernels-tests/oracle/make_heuristics_reference.py`), and their posteriors
//! on synthetic reaches.

use bodygen::heuristics::{Heuristic, active_wrist, fit_line, fit_parabola, posterior};
use bodygen::ik::{IkOptions, fit};
use bodygen::scene::Scene;
use bodygen::synth::{SynthOptions, synthesize};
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

#[test]
fn heuristics_grow_surer_of_the_true_target_as_the_reach_unfolds() {
    let scene = Scene::load("standing", "male").expect("scene");
    let models = [
        Heuristic::Distance { theta: 10.0 },
        Heuristic::LinH {
            history: 5,
            shifts: 2,
            beta: 10.0,
        },
        Heuristic::ParamH {
            history: 8,
            shifts: 2,
            beta: 10.0,
            extrapolate: 1.0,
        },
    ];
    for h in models {
        let (mut early, mut late) = (0.0, 0.0);
        for target in 1..=18 {
            let t = synthesize(
                &scene,
                target,
                &SynthOptions {
                    seed: 9,
                    ..SynthOptions::default()
                },
            )
            .expect("synth");
            let f = fit(&scene.model, &t.recording, &IkOptions::default()).expect("ik");
            let n = f.times.len();
            let prob = |fraction: f64| {
                let stop = ((n - 1) as f64 * fraction).round() as usize;
                let w = active_wrist(&f.wrists[..=stop]);
                let path: Vec<DVec3> = f.wrists.iter().map(|x| x[w]).collect();
                posterior(
                    &h.log_likelihoods(&path, &f.times, stop, &scene.targets)
                        .expect("ll"),
                )[target - 1]
            };
            early += prob(0.35) / 18.0;
            late += prob(0.8) / 18.0;
        }
        assert!(
            late > early && late > 2.0 / 18.0,
            "{}: mean P(true target) {early:.3} at 35 %, {late:.3} at 80 %",
            h.name()
        );
    }
}
