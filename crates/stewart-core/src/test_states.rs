//! Deterministic workspace states shared by the unit tests: within ±2 cm and ±0.15 rad of the
//! default home pose, with |v| ≤ 0.35 m/s and |w| ≤ 1.7 rad/s (docs/equations.md §7).

use nalgebra::Vector6;

use crate::kinematics::Pose;

/// Forty poses `[px, py, pz, roll, pitch, yaw]`.
pub fn poses() -> Vec<Vector6<f64>> {
    (0..40)
        .map(|k| {
            let f = k as f64;
            Vector6::new(
                0.02 * (0.3 * f).sin(),
                0.02 * (0.7 * f + 1.0).sin(),
                0.21 + 0.02 * (1.3 * f + 2.0).sin(),
                0.15 * (0.9 * f + 0.5).sin(),
                0.15 * (1.7 * f + 0.2).sin(),
                0.15 * (2.3 * f + 0.1).sin(),
            )
        })
        .collect()
}

/// The `k`-th twist `[v; w]`.
pub fn twist(k: usize) -> Vector6<f64> {
    let f = k as f64;
    Vector6::new(
        0.2 * (f + 0.1).sin(),
        0.2 * (2.0 * f).cos(),
        0.1 * (3.0 * f).sin(),
        1.0 * (0.5 * f).cos(),
        0.8 * (1.5 * f).sin(),
        -0.7 * (0.2 * f).cos(),
    )
}

/// Thirty (pose, twist) pairs.
pub fn states() -> Vec<(Pose, Vector6<f64>)> {
    poses()
        .iter()
        .take(30)
        .enumerate()
        .map(|(k, x)| (Pose::from_vector(x), twist(k)))
        .collect()
}

/// A reproducible stream of numbers uniform in `[0, 1)` from `seed`: a 64-bit linear
/// congruential generator (no dependency, the same on every machine).
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// [`uniform`] mapped to `[-1, 1)`.
pub fn symmetric(seed: u64) -> impl FnMut() -> f64 {
    let mut u = uniform(seed);
    move || u() * 2.0 - 1.0
}
