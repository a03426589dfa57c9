//! Criterion bench of DTW between 3-D paths of lengths 10 to 200 (no window),
//! the sizes of BodyGen's wrist-path comparisons. `benches/compare_dtaidistance.py`
//! times dtaidistance's C version on the same paths beside it.

use std::hint::black_box;

use bodygen::dtw::distance;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

/// Deterministic wiggly paths (the same formula as compare_dtaidistance.py).
fn path(n: usize, phase: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            [
                (t * 6.0 + phase).sin(),
                (t * 4.0).cos() * 0.5,
                t + phase * 0.1,
            ]
        })
        .collect()
}

fn dtw(c: &mut Criterion) {
    let mut group = c.benchmark_group("dtw");
    for n in [10, 25, 50, 100, 200] {
        let (a, b) = (path(n, 0.0), path(n, 0.3));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
            bench.iter(|| distance(black_box(&a), black_box(&b), None).expect("dtw"))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2));
    targets = dtw
}
criterion_main!(benches);
