//! The dominant mode of the pose hypotheses and their fusion into one measurement.
//!
//! Mean-shift with a Gaussian kernel in (x, y, θ) (bandwidths [`Bandwidth`]; θ differences
//! wrapped, θ means circular), each hypothesis weighted by its confidence. It climbs from a hint
//! (the filter's predicted pose) and, unless the mode found there holds half of all the weight,
//! from the [`STARTS`] most confident hypotheses; the mode with the largest kernel density wins: with one landmark misread, its pairs scatter while
//! the pairs of the good landmarks agree. Hypotheses within `gate` bandwidths of the mode are the
//! inliers; the rest are rejected.
//!
//! The inliers fuse in information form, weighted by confidence: the pose is the mode plus
//! `(Σ cᵢ Iᵢ)⁻¹ Σ cᵢ Iᵢ (hᵢ − mode)`. The pairs share landmarks (each of n landmarks is in n − 1
//! of them), so the information is the confidence-weighted mean of the pairs' `Iᵢ` times
//! `m / (n − 1)` for m pairs: each measurement counted once.
//!
//! Guarantees: pure, no allocation; at most `MAX_ITERATIONS` shifts per start; `None` without
//! hypotheses of positive confidence.

use nalgebra::{Matrix3, Vector3};
use nbh_runtime::Pose2;
use nbh_runtime::builtins::wrap_angle;

use crate::heading_difference;
use crate::triangulate::Hypothesis;

/// Kernel widths: one σ of the Gaussian kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bandwidth {
    /// m.
    pub position: f64,
    /// rad.
    pub heading: f64,
}

/// The climbs start from this many of the most confident hypotheses (and the hint).
pub const STARTS: usize = 3;
const MAX_ITERATIONS: usize = 20;
/// A shift shorter than this (in bandwidths) has converged (the fusion, not the mode, gives the
/// pose: the mode only has to be good enough to pick the inliers).
const CONVERGED: f64 = 1e-2;

/// A mode and its kernel density (the weighted sum of kernels there).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    pub pose: Pose2,
    pub density: f64,
}

/// Squared distance of `a` from `b` in bandwidths.
pub fn distance2(a: Pose2, b: Pose2, bw: &Bandwidth) -> f64 {
    let (dx, dy) = ((a.x - b.x) / bw.position, (a.y - b.y) / bw.position);
    let dt = heading_difference(a.theta, b.theta) / bw.heading;
    dx * dx + dy * dy + dt * dt
}

/// Beyond this squared distance (5 bandwidths) a kernel is taken for 0 (e^−12.5 < 4 · 10⁻⁶).
const KERNEL_CUT: f64 = 25.0;

/// One mean-shift step from `at`: the kernel-weighted mean and the density at `at`. The mean is
/// taken of the offsets from `at` with θ wrapped (the kernel is narrow next to 2π, so this is the
/// circular mean without a sine and cosine per hypothesis).
fn shift(at: Pose2, hypotheses: &[Hypothesis], bw: &Bandwidth) -> (Pose2, f64) {
    let (mut weight, mut x, mut y, mut t) = (0.0, 0.0, 0.0, 0.0);
    for h in hypotheses {
        let (dx, dy, dt) = (h.pose.x - at.x, h.pose.y - at.y, heading_difference(h.pose.theta, at.theta));
        let d2 = (dx * dx + dy * dy) / (bw.position * bw.position) + dt * dt / (bw.heading * bw.heading);
        if d2 > KERNEL_CUT {
            continue;
        }
        let w = h.conf * (-0.5 * d2).exp();
        weight += w;
        x += w * dx;
        y += w * dy;
        t += w * dt;
    }
    if weight <= 1e-300 {
        return (at, 0.0);
    }
    (Pose2::new(at.x + x / weight, at.y + y / weight, wrap_angle(at.theta + t / weight)), weight)
}

fn climb(mut at: Pose2, hypotheses: &[Hypothesis], bw: &Bandwidth) -> Mode {
    for _ in 0..MAX_ITERATIONS {
        let (next, _) = shift(at, hypotheses, bw);
        let moved = distance2(next, at, bw);
        at = next;
        if moved < CONVERGED * CONVERGED {
            break;
        }
    }
    Mode { pose: at, density: shift(at, hypotheses, bw).1 }
}

/// The densest mode of `hypotheses` (see the module doc); `hint` is one more start, climbed
/// first: a mode there with at least half of all the hypotheses' weight is taken at once (no
/// other mode can be denser), which is the usual case of a robot that is tracked.
pub fn dominant_mode(hypotheses: &[Hypothesis], hint: Option<Pose2>, bw: &Bandwidth) -> Option<Mode> {
    let total: f64 = hypotheses.iter().map(|h| h.conf.max(0.0)).sum();
    let tracked = hint.map(|at| climb(at, hypotheses, bw));
    if let Some(mode) = tracked.filter(|m| m.density > 0.0 && m.density >= 0.5 * total) {
        return Some(mode);
    }
    // The most confident few, without sorting (no allocation): repeatedly the best not yet taken.
    let mut starts = [usize::MAX; STARTS];
    for k in 0..STARTS {
        let untaken = hypotheses.iter().enumerate().filter(|(i, h)| h.conf > 0.0 && !starts[..k].contains(i));
        let Some((best, _)) = untaken.max_by(|a, b| a.1.conf.total_cmp(&b.1.conf)) else { break };
        starts[k] = best;
    }
    let climbed = starts.iter().filter(|&&i| i != usize::MAX).map(|&i| climb(hypotheses[i].pose, hypotheses, bw));
    let mut best: Option<Mode> = tracked.filter(|m| m.density > 0.0);
    for mode in climbed {
        if mode.density > 0.0 && best.is_none_or(|b| mode.density > b.density) {
            best = Some(mode);
        }
    }
    best
}

/// The inliers of a mode fused into one pose measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fused {
    pub pose: Pose2,
    pub covariance: Matrix3<f64>,
    pub inliers: usize,
    pub outliers: usize,
    /// Distinct observations among the inliers' pairs.
    pub landmarks: usize,
    /// The same, a bit per observation index.
    pub used: u32,
}

/// Fuses the hypotheses within `gate` bandwidths of `mode` (see the module doc); `None` when the
/// inliers' information is singular.
pub fn fuse(hypotheses: &[Hypothesis], mode: Pose2, bw: &Bandwidth, gate: f64) -> Option<Fused> {
    let (mut info, mut pull, mut weight, mut inliers, mut seen) = (Matrix3::zeros(), Vector3::zeros(), 0.0, 0, 0u32);
    for h in hypotheses.iter().filter(|h| h.conf > 0.0 && distance2(h.pose, mode, bw) <= gate * gate) {
        let weighted = h.info * h.conf;
        let offset = Vector3::new(h.pose.x - mode.x, h.pose.y - mode.y, heading_difference(h.pose.theta, mode.theta));
        info += weighted;
        pull += weighted * offset;
        weight += h.conf;
        inliers += 1;
        seen |= (1 << h.pair[0]) | (1 << h.pair[1]);
    }
    let inverse = info.try_inverse()?;
    let shift = inverse * pull;
    let landmarks = seen.count_ones() as usize;
    // (Σ cᵢ Iᵢ / Σ cᵢ · m / (n − 1))⁻¹
    let scale = weight * landmarks.saturating_sub(1).max(1) as f64 / inliers as f64;
    Some(Fused {
        pose: Pose2::new(mode.x + shift.x, mode.y + shift.y, wrap_angle(mode.theta + shift.z)),
        covariance: inverse * scale,
        inliers,
        outliers: hypotheses.iter().filter(|h| h.conf > 0.0).count() - inliers,
        landmarks,
        used: seen,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hypothesis(x: f64, y: f64, theta: f64, conf: f64, pair: [u8; 2]) -> Hypothesis {
        Hypothesis { pose: Pose2::new(x, y, theta), info: Matrix3::from_diagonal_element(100.0), conf, pair }
    }

    const BW: Bandwidth = Bandwidth { position: 0.3, heading: 0.2 };

    #[test]
    fn the_mode_of_agreeing_hypotheses_wins_over_a_more_confident_stray_one() {
        let hyps = [
            hypothesis(1.0, 1.0, 3.1, 0.5, [0, 1]),
            hypothesis(1.05, 0.95, -3.1, 0.5, [0, 2]),
            hypothesis(0.95, 1.02, 3.13, 0.5, [1, 2]),
            hypothesis(-2.0, 0.0, 0.0, 0.9, [2, 3]),
        ];
        let mode = dominant_mode(&hyps, None, &BW).unwrap();
        assert!((mode.pose.x - 1.0).abs() < 0.05 && (mode.pose.y - 0.99).abs() < 0.05);
        // Headings on both sides of ±π average across the seam, not to 0.
        assert!(wrap_angle(mode.pose.theta - 3.1367).abs() < 0.05, "{}", mode.pose.theta);
        let fused = fuse(&hyps, mode.pose, &BW, 3.0).unwrap();
        assert_eq!((fused.inliers, fused.outliers, fused.landmarks), (3, 1, 3));
        // Three hypotheses of information 100 over three landmarks: (3 − 1) / 300.
        assert!((fused.covariance[(0, 0)] - 2.0 / 300.0).abs() < 1e-12);
        assert!((fused.pose.x - 1.0).abs() < 1e-9 && (fused.pose.y - 0.99).abs() < 1e-9);
    }

    #[test]
    fn no_confident_hypothesis_no_mode() {
        assert_eq!(dominant_mode(&[], Some(Pose2::default()), &BW), None);
        assert_eq!(dominant_mode(&[hypothesis(0.0, 0.0, 0.0, 0.0, [0, 1])], None, &BW), None);
    }
}
