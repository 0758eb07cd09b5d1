//! The distance between two line segments, robust to parallel, crossing, touching and
//! degenerate (zero-length) segments.

use nalgebra::Vector3;

/// The closest points of the segments `p0 → p1` and `q0 → q1`: `(distance, s, t)` with the
/// points `p0 + s (p1 - p0)` and `q0 + t (q1 - q0)`, `s, t ∈ [0, 1]`.
///
/// The squared distance is a convex quadratic in `(s, t)` over the unit square. Its minimum is
/// found by minimising over `s` for the unconstrained `t` and clamping, then re-solving the
/// other parameter against the clamped one (each one-dimensional problem is exact), with the
/// zero-length and parallel cases taken apart explicitly so that no division by a vanishing
/// determinant happens.
#[inline]
pub fn segment_distance(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> (f64, f64, f64) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    // Lengths below this (squared, relative to the segments' scale) count as points.
    let tiny = 1e-300_f64.max(f64::EPSILON * f64::EPSILON * (a + e + r.norm_squared()));
    let (s, t) = if a <= tiny && e <= tiny {
        (0.0, 0.0)
    } else if a <= tiny {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= tiny {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let det = a * e - b * b;
            // Parallel (or nearly): any s gives the same line distance; start from s = 0 and
            // let the clamping of t and the re-solve of s find the closest pair.
            let mut s = if det > f64::EPSILON * a * e {
                ((b * f - c * e) / det).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let gap = (p0 + d1 * s) - (q0 + d2 * t);
    (gap.norm(), s, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    /// Independent reference: the distance from the point `p(s)` to the second segment (a
    /// projection clamped to it) is convex in `s`, so a ternary search over `s` finds the
    /// minimum.
    fn brute(p0: &Vector3<f64>, p1: &Vector3<f64>, q0: &Vector3<f64>, q1: &Vector3<f64>) -> f64 {
        let to_q = |x: Vector3<f64>| {
            let d = q1 - q0;
            let t = if d.norm_squared() > 0.0 {
                ((x - q0).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (x - (q0 + d * t)).norm()
        };
        let at = |s: f64| to_q(p0 + (p1 - p0) * s);
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        for _ in 0..200 {
            let a = lo + (hi - lo) / 3.0;
            let b = hi - (hi - lo) / 3.0;
            if at(a) <= at(b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        at(0.5 * (lo + hi)).min(at(0.0)).min(at(1.0))
    }

    #[test]
    fn crossing_segments_meet() {
        let (d, s, t) = segment_distance(
            &v(-1.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(0.0, -1.0, 0.0),
            &v(0.0, 1.0, 0.0),
        );
        assert_eq!(d, 0.0);
        assert_eq!((s, t), (0.5, 0.5));
        // Skew, one above the other.
        let (d, _, _) = segment_distance(
            &v(-1.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(0.0, -1.0, 0.3),
            &v(0.0, 1.0, 0.3),
        );
        assert!((d - 0.3).abs() < 1e-15);
    }

    #[test]
    fn parallel_segments_overlapping_and_apart() {
        // Overlapping along the line: the distance between the lines.
        let (d, _, _) = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(2.0, 0.0, 0.0),
            &v(1.0, 0.5, 0.0),
            &v(3.0, 0.5, 0.0),
        );
        assert!((d - 0.5).abs() < 1e-15, "{d}");
        // Collinear and disjoint: the gap between the facing ends.
        let (d, s, t) = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(3.0, 0.0, 0.0),
            &v(2.0, 0.0, 0.0),
        );
        assert!((d - 1.0).abs() < 1e-15, "{d}");
        assert_eq!((s, t), (1.0, 1.0));
        // Parallel, offset and disjoint along the line.
        let (d, _, _) = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(4.0, 4.0, 0.0),
            &v(5.0, 4.0, 0.0),
        );
        assert!((d - 5.0).abs() < 1e-14, "{d}");
        // Antiparallel, nearly parallel.
        let (d, _, _) = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(1.0, 1.0, 1e-12),
            &v(0.0, 1.0, 0.0),
        );
        assert!((d - 1.0).abs() < 1e-12, "{d}");
    }

    #[test]
    fn touching_at_ends_and_at_an_interior_point() {
        let (d, _, _) = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(1.0, 1.0, 0.0),
        );
        assert_eq!(d, 0.0);
        // A T: the end of one on the middle of the other.
        let (d, s, t) = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(2.0, 0.0, 0.0),
            &v(1.0, 1.0, 0.0),
            &v(1.0, 0.0, 0.0),
        );
        assert_eq!(d, 0.0);
        assert_eq!((s, t), (0.5, 1.0));
    }

    #[test]
    fn degenerate_segments_are_points() {
        let p = v(0.3, 0.4, 0.0);
        // Point to point.
        let (d, _, _) = segment_distance(&p, &p, &v(0.0, 0.0, 0.0), &v(0.0, 0.0, 0.0));
        assert!((d - 0.5).abs() < 1e-15);
        // Point to segment, on each side and beyond its ends.
        let (d, _, t) = segment_distance(&p, &p, &v(0.0, 0.0, 0.0), &v(1.0, 0.0, 0.0));
        assert!((d - 0.4).abs() < 1e-15 && (t - 0.3).abs() < 1e-15);
        let (d, s, _) = segment_distance(&v(-1.0, 0.0, 0.0), &v(1.0, 0.0, 0.0), &p, &p);
        assert!((d - 0.4).abs() < 1e-15 && (s - 0.65).abs() < 1e-15);
        let (d, _, _) =
            segment_distance(&v(2.0, 0.0, 0.0), &v(2.0, 0.0, 0.0), &p, &v(1.0, 0.0, 0.0));
        assert!((d - 1.0).abs() < 1e-15, "{d}");
        // Both degenerate and coincident.
        assert_eq!(segment_distance(&p, &p, &p, &p).0, 0.0);
    }

    #[test]
    fn random_segments_match_a_brute_force_search() {
        // A fixed linear congruential sequence: no dependency, reproducible.
        let mut next = crate::test_states::symmetric(0x2545_f491_4f6c_dd1d_u64);
        for k in 0..300 {
            let mut pts: Vec<Vector3<f64>> = (0..4).map(|_| v(next(), next(), next())).collect();
            match k % 4 {
                1 => {
                    // parallel
                    let d = pts[1] - pts[0];
                    pts[3] = pts[2] + d * (0.3 + next().abs());
                }
                2 => pts[1] = pts[0], // degenerate
                _ => {}
            }
            let (d, s, t) = segment_distance(&pts[0], &pts[1], &pts[2], &pts[3]);
            assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t));
            let b = brute(&pts[0], &pts[1], &pts[2], &pts[3]);
            assert!((d - b).abs() < 1e-12, "case {k}: {d} vs brute {b}");
        }
    }
}
