//! Path-alignment scores: exact dynamic time warping (VLN-CE nDTW) and VLN-PE's nearest-point score.

use nalgebra::Point3;

/// Exact dynamic-time-warping distance between `path` and `reference`: the least total `dist` over monotone
/// alignments that match both first and both last points, with steps (i+1, j), (i, j+1), (i+1, j+1).
/// `None` if either is empty. O(|path| · |reference|) time, O(|reference|) memory.
///
/// VLN-CE calls `fastdtw(radius = 1)`, an approximation that is never below the exact value, so nDTW here is ≥
/// VLN-CE's and equal whenever fastdtw finds the optimum (always for short paths).
pub fn dtw_distance(
    path: &[Point3<f64>],
    reference: &[Point3<f64>],
    dist: impl Fn(&Point3<f64>, &Point3<f64>) -> f64,
) -> Option<f64> {
    let (first, rest) = path.split_first()?;
    if reference.is_empty() {
        return None;
    }
    // row[j] = cost of the best alignment of path[..=i] with reference[..=j].
    let mut row: Vec<f64> = Vec::with_capacity(reference.len());
    let mut acc = 0.0;
    for r in reference {
        acc += dist(first, r);
        row.push(acc);
    }
    for p in rest {
        let mut diagonal = row[0];
        row[0] += dist(p, &reference[0]);
        for j in 1..reference.len() {
            let up = row[j];
            let best = up.min(row[j - 1]).min(diagonal);
            diagonal = up;
            row[j] = best + dist(p, &reference[j]);
        }
    }
    row.last().copied()
}

/// VLN-CE normalised DTW: exp(−DTW(path, reference) / (|reference| · threshold)), in (0, 1]. 0 when either path is
/// empty or `threshold_m` is not > 0 (no alignment is defined).
pub fn ndtw(
    path: &[Point3<f64>],
    reference: &[Point3<f64>],
    threshold_m: f64,
    dist: impl Fn(&Point3<f64>, &Point3<f64>) -> f64,
) -> f64 {
    if threshold_m.is_nan() || threshold_m <= 0.0 {
        return 0.0;
    }
    match dtw_distance(path, reference, dist) {
        Some(d) => (-d / (reference.len() as f64 * threshold_m)).exp(),
        None => 0.0,
    }
}

/// VLN-PE's "nDTW" (not a DTW): the mean over path points of exp(−min_j dist(p_i, r_j)² / (2 · threshold²)), in
/// [0, 1]. 0 when either is empty or `threshold_m` is not > 0 (VLN-PE returns 0 for an empty trajectory).
pub fn nearest_point_score(
    path: &[Point3<f64>],
    reference: &[Point3<f64>],
    threshold_m: f64,
    dist: impl Fn(&Point3<f64>, &Point3<f64>) -> f64,
) -> f64 {
    if path.is_empty() || reference.is_empty() || threshold_m.is_nan() || threshold_m <= 0.0 {
        return 0.0;
    }
    let two_sigma_sq = 2.0 * threshold_m * threshold_m;
    let total: f64 = path
        .iter()
        .map(|p| {
            let nearest = reference
                .iter()
                .map(|r| dist(p, r))
                .fold(f64::INFINITY, f64::min);
            (-(nearest * nearest) / two_sigma_sq).exp()
        })
        .sum();
    total / path.len() as f64
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use approx::assert_relative_eq;

    use super::*;
    use crate::metrics::{xy_distance, xyz_distance};

    fn line(xs: &[f64]) -> Vec<Point3<f64>> {
        xs.iter().map(|&x| Point3::new(x, 0.0, 0.0)).collect()
    }

    #[test]
    fn identical_paths_have_zero_dtw() {
        let a = line(&[0.0, 1.0, 2.5, 4.0]);
        assert_eq!(dtw_distance(&a, &a, xyz_distance), Some(0.0));
        assert_relative_eq!(ndtw(&a, &a, 3.0, xyz_distance), 1.0);
    }

    #[test]
    fn dtw_hand_computed() {
        // P = 0,1,2,3,4 against R = 0,2.5,5 on a line. Cost matrix |p − r|:
        //   0: 0   2.5 5        cumulative: 0  2.5 7.5
        //   1: 1   1.5 4                    1  1.5 5.5
        //   2: 2   0.5 3                    3  1.5 4.5
        //   3: 3   0.5 2                    6  2.0 3.5
        //   4: 4   1.5 1                   10  3.5 3.0
        let p = line(&[0.0, 1.0, 2.0, 3.0, 4.0]);
        let r = line(&[0.0, 2.5, 5.0]);
        assert_relative_eq!(
            dtw_distance(&p, &r, xyz_distance).unwrap(),
            3.0,
            epsilon = 1e-12
        );
        // Symmetric.
        assert_relative_eq!(
            dtw_distance(&r, &p, xyz_distance).unwrap(),
            3.0,
            epsilon = 1e-12
        );
        // nDTW = exp(−3 / (3 · 3)).
        assert_relative_eq!(
            ndtw(&p, &r, 3.0, xyz_distance),
            (-1.0f64 / 3.0).exp(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn dtw_single_points() {
        // One agent point is matched to every reference point: 0 + 2 = 2.
        let p = line(&[0.0]);
        let r = line(&[0.0, 2.0]);
        assert_relative_eq!(dtw_distance(&p, &r, xyz_distance).unwrap(), 2.0);
        assert_relative_eq!(
            ndtw(&p, &r, 3.0, xyz_distance),
            (-2.0f64 / 6.0).exp(),
            epsilon = 1e-12
        );
        // And every agent point to a one-point reference: 1 + 2 + 3.
        let p = line(&[1.0, 2.0, 3.0]);
        let r = line(&[0.0]);
        assert_relative_eq!(dtw_distance(&p, &r, xyz_distance).unwrap(), 6.0);
    }

    #[test]
    fn dtw_with_offset_paths() {
        // Parallel paths 1 m apart, same sampling: every matched pair costs 1, diagonal alignment, 3 pairs.
        let p: Vec<_> = (0..3).map(|i| Point3::new(i as f64, 1.0, 0.0)).collect();
        let r = line(&[0.0, 1.0, 2.0]);
        assert_relative_eq!(
            dtw_distance(&p, &r, xyz_distance).unwrap(),
            3.0,
            epsilon = 1e-12
        );
    }

    #[test]
    fn empty_inputs_are_defined() {
        let a = line(&[0.0, 1.0]);
        assert_eq!(dtw_distance(&[], &a, xyz_distance), None);
        assert_eq!(dtw_distance(&a, &[], xyz_distance), None);
        assert_eq!(ndtw(&[], &a, 3.0, xyz_distance), 0.0);
        assert_eq!(ndtw(&a, &[], 3.0, xyz_distance), 0.0);
        assert_eq!(ndtw(&a, &a, 0.0, xyz_distance), 0.0);
        assert_eq!(nearest_point_score(&[], &a, 3.0, xy_distance), 0.0);
        assert_eq!(nearest_point_score(&a, &[], 3.0, xy_distance), 0.0);
        assert_eq!(nearest_point_score(&a, &a, f64::NAN, xy_distance), 0.0);
    }

    #[test]
    fn nearest_point_score_hand_computed() {
        // Nearest reference distances of 0,1,2,3,4 to {0, 2.5, 5}: 0, 1, 0.5, 0.5, 1.
        let p = line(&[0.0, 1.0, 2.0, 3.0, 4.0]);
        let r = line(&[0.0, 2.5, 5.0]);
        let g = |d: f64| (-(d * d) / 18.0).exp();
        let expected = (g(0.0) + g(1.0) + g(0.5) + g(0.5) + g(1.0)) / 5.0;
        assert_relative_eq!(
            nearest_point_score(&p, &r, 3.0, xy_distance),
            expected,
            epsilon = 1e-12
        );
        assert_relative_eq!(expected, 0.972_866, epsilon = 1e-6);
        // It ignores order: the reversed path scores the same (DTW would not).
        let reversed: Vec<_> = p.iter().rev().copied().collect();
        assert_relative_eq!(
            nearest_point_score(&reversed, &r, 3.0, xy_distance),
            expected,
            epsilon = 1e-12
        );
        assert!(dtw_distance(&reversed, &r, xyz_distance).unwrap() > 3.0);
    }

    #[test]
    fn nearest_point_score_uses_the_given_distance() {
        // 4 m above the reference: xy distance 0 → 1; 3-D distance 4 → exp(−16/18).
        let p = vec![Point3::new(0.0, 0.0, 4.0)];
        let r = line(&[0.0]);
        assert_relative_eq!(nearest_point_score(&p, &r, 3.0, xy_distance), 1.0);
        assert_relative_eq!(
            nearest_point_score(&p, &r, 3.0, xyz_distance),
            (-16.0f64 / 18.0).exp(),
            epsilon = 1e-12
        );
    }
}
