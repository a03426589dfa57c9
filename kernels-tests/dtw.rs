//! DTW against dtaidistance 2.5 (`dtw_ndim.distance`) on seeded random 3-D
//! paths of different lengths, with and without a window. The references were
//! written by `kernels-tests/oracle/make_dtw_reference.py`.

use bodygen::dtw::distance;

#[derive(serde::Deserialize)]
struct Case {
    a: Vec<[f64; 3]>,
    b: Vec<[f64; 3]>,
    window: Option<usize>,
    distance: f64,
}

#[derive(serde::Deserialize)]
struct Reference {
    cases: Vec<Case>,
}

#[test]
fn dtw_matches_dtaidistance() {
    let text = include_str!("oracle/dtw_reference.json");
    let reference: Reference = serde_json::from_str(text).expect("reference json");
    assert!(reference.cases.len() >= 100);
    for (i, c) in reference.cases.iter().enumerate() {
        let d = distance(&c.a, &c.b, c.window).expect("distance");
        assert!(
            (d - c.distance).abs() <= 1e-12 * c.distance.max(1.0),
            "case {i} ({}×{} points, window {:?}): {d} vs dtaidistance {}",
            c.a.len(),
            c.b.len(),
            c.window,
            c.distance
        );
    }
}
