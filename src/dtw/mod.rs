//! Dynamic time warping between multi-dimensional paths (the BodyGen
//! likelihood compares observed and planned wrist paths with it).
//!
//! The definition is dtaidistance's `dtw_ndim.distance`: the local cost is the
//! squared Euclidean distance between points, the accumulated cost follows
//! `D(i, j) = d(i, j) + min(D(i−1, j−1), D(i−1, j), D(i, j−1))`, and the
//! distance is `√D(n−1, m−1)`. With a Sakoe–Chiba `window` w, row i only
//! visits columns `max(0, i − max(0, n−m) − w + 1) ≤ j < min(m, i + max(0, m−n) + w)`
//! (dtaidistance's band, which widens with the difference in length).

use crate::error::Error;

/// The DTW distance between paths `a` and `b` (same units as the points),
/// whose points (arrays or slices) all have one dimension.
pub fn distance<P: AsRef<[f64]>>(a: &[P], b: &[P], window: Option<usize>) -> Result<f64, Error> {
    let (n, m) = (a.len(), b.len());
    if n == 0 || m == 0 {
        return Err(Error::Invalid(format!(
            "DTW needs two non-empty paths (got {n} and {m} points)"
        )));
    }
    let dimension = a[0].as_ref().len();
    if let Some(i) = a
        .iter()
        .chain(b)
        .position(|p| p.as_ref().len() != dimension)
    {
        return Err(Error::Invalid(format!(
            "DTW: point {i} of the paths has {} coordinates, the first {dimension}",
            a.iter().chain(b).nth(i).map_or(0, |p| p.as_ref().len())
        )));
    }
    if let Some(i) = a
        .iter()
        .chain(b)
        .position(|p| p.as_ref().iter().any(|x| !x.is_finite()))
    {
        return Err(Error::Invalid(format!(
            "DTW: point {i} of the paths is not finite"
        )));
    }
    let w = window.unwrap_or(n.max(m)).max(1);
    let (extra_n, extra_m) = (n.saturating_sub(m), m.saturating_sub(n));
    // prev[j + 1] = D(i − 1, j), row[j + 1] = D(i, j); index 0 is the border.
    let mut prev = vec![f64::INFINITY; m + 1];
    let mut row = vec![f64::INFINITY; m + 1];
    prev[0] = 0.0;
    // Per row, two independent (vectorisable) passes: the local costs, and
    // cost + min(D(i−1, j−1), D(i−1, j)); then one sequential scan adds the
    // left neighbour: D(i, j) = min(that, cost + D(i, j−1)). Adding the same
    // cost before or after taking the minimum gives the same float.
    let mut costs = vec![0.0; m];
    let mut via_above = vec![0.0; m];
    for (i, p) in a.iter().enumerate() {
        let p = p.as_ref();
        let start = (i + 1).saturating_sub(extra_n + w);
        let end = m.min(i + extra_m + w);
        let cost = &mut costs[start..end];
        for (c, q) in cost.iter_mut().zip(&b[start..end]) {
            let mut sum = 0.0;
            for (x, y) in p.iter().zip(q.as_ref()) {
                let d = x - y;
                sum += d * d;
            }
            *c = sum;
        }
        let above = &mut via_above[start..end];
        for (((v, c), diag), up) in above
            .iter_mut()
            .zip(cost.iter())
            .zip(&prev[start..end])
            .zip(&prev[start + 1..=end])
        {
            *v = c + diag.min(*up);
        }
        row.fill(f64::INFINITY);
        let mut left = f64::INFINITY;
        for ((out, v), c) in row[start + 1..=end]
            .iter_mut()
            .zip(above.iter())
            .zip(cost.iter())
        {
            left = v.min(c + left);
            *out = left;
        }
        std::mem::swap(&mut prev, &mut row);
    }
    Ok(prev[m].sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_cases() {
        // Identical paths: zero.
        let a = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert_eq!(distance(&a, &a, None).ok(), Some(0.0));
        // A repeated point warps for free.
        let b = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert_eq!(distance(&a, &b, None).ok(), Some(0.0));
        // One point against two: √(1² + 2²) along the only path.
        let one = [[0.0]];
        let two = [[1.0], [2.0]];
        assert!((distance(&one, &two, None).unwrap_or(0.0) - 5f64.sqrt()).abs() < 1e-15);
        // Shifted by 1 in x at every point: √n.
        let c = [[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]];
        assert!((distance(&a, &c, Some(1)).unwrap_or(0.0) - 3f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_an_error() {
        let a: [[f64; 3]; 0] = [];
        assert!(distance(&a, &[[0.0; 3]], None).is_err());
        assert!(distance(&[[f64::NAN, 0.0, 0.0]], &[[0.0; 3]], None).is_err());
        let (three, six) = (vec![0.0; 3], vec![0.0; 6]);
        let mixed = distance(&[three.as_slice()], &[six.as_slice()], None);
        assert!(mixed.is_err_and(|e| e.to_string().contains("6 coordinates, the first 3")));
    }
}
