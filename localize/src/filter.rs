//! The pose filter: an extended Kalman filter over (x, y, θ) in the map's frame, moved by
//! odometry and corrected by the triangulation.
//!
//! - **Predict** ([`Localizer::predict`]): the odometry increment (dx, dy, dθ in the robot frame
//!   at the last update) is composed onto the pose. Its noise grows with the motion (a share of
//!   the distance and of the turn, and turn per metre walked) and with time (`drift`, for pushes
//!   and slips that odometry does not see), so the confidence drops while nothing is seen.
//! - **Update** ([`Localizer::update`]): one hypothesis per pair of distinct landmarks
//!   ([`crate::triangulate`]); the dominant mode and its inliers ([`crate::meanshift`]) give one
//!   fused pose. An observation whose own range and bearing then disagree with that pose (beyond
//!   `single_gate`, the pose's uncertainty counted) was misread: its pairs are dropped and the
//!   rest fused again. From the fused pose, Gauss–Newton fits the pose to the ranges and
//!   bearings of the inliers' landmarks, each counted once (noise as for one landmark: the
//!   model's σ, variance × `measurement_inflation` / confidence); that pose and its covariance
//!   (at least `min_sigma`) are the measurement. It corrects the filter when its Mahalanobis
//!   distance is within `gate`. Without a pair, each landmark's range and bearing correct the
//!   filter on its own (gated by `single_gate`): a heading and range constraint.
//! - **Recovery**: a measurement outside the gate is a candidate pose, moved by odometry like the
//!   estimate. When `reinit_after` rejected measurements in a row agree with the candidate, the
//!   robot was carried elsewhere (or the estimate was wrong): the filter restarts at the newest
//!   one. While a candidate stands, the confidence is halved. A fall ([`Localizer::fell`]) adds
//!   uncertainty, most of it to the heading.
//! - **Confidence**: `exp(−½ (σ²_xy / conf_position² + σ²_θ / conf_heading²))`, σ²_xy the mean of
//!   the x and y variances; 0 before the first measurement.
//!
//! Guarantees: no allocation (the hypotheses live in a fixed array of [`MAX_PAIRS`]); the
//! covariance stays symmetric (Joseph form, symmetrised); non-finite input is ignored, never
//! stored; deterministic.

use nalgebra::{Matrix2, Matrix2x3, Matrix3, Vector2, Vector3};
use nbh_hal::body::odometry::compose;
use nbh_runtime::builtins::wrap_angle;
use nbh_runtime::{Pose2, Vec2};

use crate::map::Map;
use crate::meanshift::{self, Bandwidth, Fused};
use crate::observe::{MAX_OBSERVATIONS, Noise, Observation};
use crate::triangulate::{Hypothesis, triangulate};

/// Pairs of [`MAX_OBSERVATIONS`] observations.
pub const MAX_PAIRS: usize = MAX_OBSERVATIONS * (MAX_OBSERVATIONS - 1) / 2;
/// Gauss–Newton steps of the final fit (from the fused pose, which is close: the second step
/// moves it by micrometres).
const REFINE_STEPS: usize = 2;

/// Every parameter of the localization (defaults in docs/localization.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub noise: Noise,
    pub bandwidth: Bandwidth,
    /// Inliers lie within this many bandwidths of the mode.
    pub inlier_gate: f64,
    /// Pair hypotheses below this confidence are not made.
    pub min_pair_conf: f64,
    /// Measurement variances × this (the noise model is not exact; the pairs' errors are not
    /// independent).
    pub measurement_inflation: f64,
    /// Smallest σ of a fused measurement: position m, heading rad.
    pub min_sigma: (f64, f64),
    /// Mahalanobis² gate of a fused measurement (3 degrees of freedom; 16.3 is 99.9 %).
    pub gate: f64,
    /// Mahalanobis² gate of a single landmark (2 degrees of freedom; 13.8 is 99.9 %).
    pub single_gate: f64,
    /// Odometry σ per metre walked (fraction), per radian turned, and turn per metre walked, rad.
    pub odometry: (f64, f64, f64),
    /// Random walk of the pose: position m/√s, heading rad/√s.
    pub drift: (f64, f64),
    /// Rejected measurements in a row that agree before the filter restarts.
    pub reinit_after: u32,
    /// σ added by a fall: position m, heading rad.
    pub fall: (f64, f64),
    /// σ at which the confidence is e^(−½): position m, heading rad.
    pub conf_sigma: (f64, f64),
}

impl Default for Params {
    fn default() -> Self {
        Params {
            noise: Noise::default(),
            bandwidth: Bandwidth { position: 0.3, heading: 0.2 },
            inlier_gate: 3.0,
            min_pair_conf: 0.02,
            measurement_inflation: 2.0,
            min_sigma: (0.03, 0.02),
            gate: 16.3,
            single_gate: 13.8,
            odometry: (0.1, 0.1, 0.05),
            drift: (0.1, 0.03),
            reinit_after: 3,
            fall: (0.1, 0.4),
            conf_sigma: (0.3, 0.35),
        }
    }
}

/// The filter's belief.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub pose: Pose2,
    pub covariance: Matrix3<f64>,
    /// In [0, 1] (see the module doc).
    pub conf: f64,
}

/// What one update did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Nothing to use: no landmark of the map seen (or none usable yet).
    Nothing,
    /// The first measurement started the filter.
    Initialised { inliers: usize, outliers: usize },
    /// The fused pair measurement corrected the filter.
    Corrected { inliers: usize, outliers: usize },
    /// The fused measurement disagreed with the filter (the `count`-th in a row).
    Rejected { count: u32 },
    /// Measurements disagreed `reinit_after` times in a row, consistently: restarted there.
    Reinitialised,
    /// Single landmarks corrected the filter (`used` of them; the others were outside the gate).
    Single { used: usize },
}

/// A measurement that disagrees with the filter, kept to see whether the next ones agree with it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Candidate {
    pose: Pose2,
    covariance: Matrix3<f64>,
    count: u32,
}

/// One robot's self-localization (see the module doc).
#[derive(Clone, Debug)]
pub struct Localizer {
    params: Params,
    /// `None` before the first measurement (and after [`Localizer::reset`]).
    state: Option<(Pose2, Matrix3<f64>)>,
    candidate: Option<Candidate>,
    /// Scratch: the pairs of the current update.
    hypotheses: [Hypothesis; MAX_PAIRS],
    /// Scratch: the usable observations of the current update, with their landmarks' positions.
    resolved: [(Vec2, Observation); MAX_OBSERVATIONS],
}

impl Localizer {
    pub fn new(params: Params) -> Localizer {
        Localizer {
            params,
            state: None,
            candidate: None,
            hypotheses: [Hypothesis::default(); MAX_PAIRS],
            resolved: [(Vec2::zeros(), Observation::default()); MAX_OBSERVATIONS],
        }
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Forgets the pose: the next measurement starts the filter (the robot was placed by hand).
    pub fn reset(&mut self) {
        self.state = None;
        self.candidate = None;
    }

    /// The current belief; `None` before the first measurement.
    pub fn estimate(&self) -> Option<Estimate> {
        let (pose, covariance) = self.state?;
        let p = &self.params;
        let position_var = 0.5 * (covariance[(0, 0)] + covariance[(1, 1)]);
        let exponent =
            position_var / (p.conf_sigma.0 * p.conf_sigma.0) + covariance[(2, 2)] / (p.conf_sigma.1 * p.conf_sigma.1);
        let doubt = if self.candidate.is_some() { 0.5 } else { 1.0 };
        Some(Estimate { pose, covariance, conf: doubt * (-0.5 * exponent).exp() })
    }

    /// The robot moved by `odometry` (robot frame at the last update) over `dt` seconds.
    pub fn predict(&mut self, odometry: Pose2, dt: f64) {
        let finite = [odometry.x, odometry.y, odometry.theta, dt].iter().all(|v| v.is_finite()) && dt >= 0.0;
        if !finite {
            return;
        }
        let p = self.params;
        let walked = odometry.x.hypot(odometry.y);
        let (along, turn, turn_per_m) = p.odometry;
        let motion_sd = Vector3::new(along * walked, along * walked, turn * odometry.theta.abs() + turn_per_m * walked);
        let move_covariance = |pose: Pose2, covariance: Matrix3<f64>| {
            let (s, c) = pose.theta.sin_cos();
            let (dx, dy) = (odometry.x, odometry.y);
            let f = Matrix3::new(1.0, 0.0, -s * dx - c * dy, 0.0, 1.0, c * dx - s * dy, 0.0, 0.0, 1.0);
            let g = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
            let q = Matrix3::from_diagonal(&motion_sd.component_mul(&motion_sd));
            let drift =
                Matrix3::from_diagonal(&Vector3::new(p.drift.0.powi(2), p.drift.0.powi(2), p.drift.1.powi(2))) * dt;
            symmetric(f * covariance * f.transpose() + g * q * g.transpose() + drift)
        };
        if let Some((pose, covariance)) = self.state {
            self.state = Some((compose(pose, odometry), move_covariance(pose, covariance)));
        }
        if let Some(c) = self.candidate.as_mut() {
            c.covariance = move_covariance(c.pose, c.covariance);
            c.pose = compose(c.pose, odometry);
        }
    }

    /// The robot fell: its heading (and somewhat its position) is less certain.
    pub fn fell(&mut self) {
        let (sp, st) = self.params.fall;
        if let Some((_, covariance)) = self.state.as_mut() {
            *covariance += Matrix3::from_diagonal(&Vector3::new(sp * sp, sp * sp, st * st));
        }
    }

    /// One update with the landmarks seen now (identities not in `map`, zero confidences and
    /// non-finite values are skipped; a landmark seen twice counts once, the more confident).
    pub fn update(&mut self, map: &Map, observations: &[Observation]) -> Outcome {
        let seen = self.resolve(map, observations);
        let pairs = self.make_pairs(seen);
        if pairs == 0 {
            return if seen > 0 { self.single_updates(seen) } else { Outcome::Nothing };
        }
        let p = self.params;
        let hypotheses = &self.hypotheses[..pairs];
        let hint = self.state.map(|(pose, _)| pose);
        let Some(mode) = meanshift::dominant_mode(hypotheses, hint, &p.bandwidth) else { return Outcome::Nothing };
        let Some(mut fused) = meanshift::fuse(hypotheses, mode.pose, &p.bandwidth, p.inlier_gate) else {
            return Outcome::Nothing;
        };
        // A misread landmark whose pairs happen to fall near the mode: its own range and bearing
        // disagree with the fused pose. Its pairs are dropped and the rest fused again.
        let misread = self.misread(seen, &fused);
        if misread != 0 {
            for h in self.hypotheses[..pairs].iter_mut() {
                if misread & ((1 << h.pair[0]) | (1 << h.pair[1])) != 0 {
                    h.conf = 0.0;
                }
            }
            match meanshift::fuse(&self.hypotheses[..pairs], fused.pose, &p.bandwidth, p.inlier_gate) {
                Some(again) => fused = Fused { outliers: pairs - again.inliers, ..again },
                None => return Outcome::Nothing,
            }
        }
        // The pose fitted to the inliers' own ranges and bearings, and its covariance.
        let (pose, mut r) = self
            .refine(fused.pose, fused.used & !misread, seen)
            .unwrap_or((fused.pose, fused.covariance * p.measurement_inflation));
        r[(0, 0)] = r[(0, 0)].max(p.min_sigma.0 * p.min_sigma.0);
        r[(1, 1)] = r[(1, 1)].max(p.min_sigma.0 * p.min_sigma.0);
        r[(2, 2)] = r[(2, 2)].max(p.min_sigma.1 * p.min_sigma.1);
        self.correct(pose, symmetric(r), fused.inliers, fused.outliers)
    }

    /// Gauss–Newton on the ranges and bearings of the resolved observations in `used` (a bit
    /// each) from `start`: the pose that fits them best, and its covariance (the observations'
    /// noise as [`Localizer::single_noise`] gives it); `None` when their information is singular.
    fn refine(&self, start: Pose2, used: u32, seen: usize) -> Option<(Pose2, Matrix3<f64>)> {
        let mut pose = start;
        let mut covariance = Matrix3::zeros();
        for _ in 0..REFINE_STEPS {
            let (mut info, mut gradient) = (Matrix3::zeros(), Vector3::zeros());
            let inliers = self.resolved[..seen].iter().enumerate().filter(|(k, _)| used & (1 << k) != 0);
            for (at, o) in inliers.map(|(_, r)| r) {
                let Some((innovation, h)) = range_bearing(pose, *at, o) else { continue };
                let weight = self.single_noise(o).try_inverse()?;
                info += h.transpose() * weight * h;
                gradient += h.transpose() * weight * innovation;
            }
            covariance = info.try_inverse()?;
            let step = covariance * gradient;
            if !step.iter().all(|v| v.is_finite()) {
                return None;
            }
            pose = Pose2::new(pose.x + step.x, pose.y + step.y, wrap_angle(pose.theta + step.z));
        }
        Some((pose, covariance))
    }

    /// The resolved observations (a bit each) whose range and bearing disagree with the fused
    /// pose beyond `single_gate`, counting the pose's own uncertainty.
    fn misread(&self, seen: usize, fused: &Fused) -> u32 {
        let mut out = 0;
        for (k, (at, o)) in self.resolved[..seen].iter().enumerate() {
            let Some((innovation, h)) = range_bearing(fused.pose, *at, o) else { continue };
            let r = self.single_noise(o);
            let s = h * fused.covariance * h.transpose() + r;
            if s.try_inverse()
                .is_some_and(|inv| (innovation.transpose() * inv * innovation)[0] > self.params.single_gate)
            {
                out |= 1 << k;
            }
        }
        out
    }

    /// The covariance the filter gives one observation's range and bearing.
    fn single_noise(&self, o: &Observation) -> Matrix2<f64> {
        let noise = self.params.noise;
        let variances = Vector2::new(noise.range_sigma(o.distance).powi(2), noise.bearing.powi(2));
        Matrix2::from_diagonal(&variances) * (self.params.measurement_inflation / o.conf)
    }

    /// Copies the usable observations into `resolved`; returns how many.
    fn resolve(&mut self, map: &Map, observations: &[Observation]) -> usize {
        let mut n = 0;
        for o in observations {
            let usable = o.conf > 0.0 && o.distance > 0.0 && o.distance.is_finite() && o.bearing.is_finite();
            let Some(at) = map.position(o.landmark).filter(|_| usable) else { continue };
            let o = Observation { conf: o.conf.min(1.0), ..*o };
            match self.resolved[..n].iter_mut().find(|(_, r)| r.landmark == o.landmark) {
                Some(twice) if twice.1.conf < o.conf => *twice = (at, o),
                Some(_) => {}
                None if n < MAX_OBSERVATIONS => {
                    self.resolved[n] = (at, o);
                    n += 1;
                }
                None => {}
            }
        }
        n
    }

    /// The hypotheses of every pair of the `seen` resolved observations; returns how many.
    fn make_pairs(&mut self, seen: usize) -> usize {
        let mut n = 0;
        for i in 0..seen {
            for j in i + 1..seen {
                let ((a, oa), (b, ob)) = (self.resolved[i], self.resolved[j]);
                let pair = [i as u8, j as u8];
                let Some(h) = triangulate(a, &oa, b, &ob, &self.params.noise, pair) else { continue };
                if h.conf >= self.params.min_pair_conf {
                    self.hypotheses[n] = h;
                    n += 1;
                }
            }
        }
        n
    }

    /// The Kalman correction with a full pose measurement `z` of covariance `r`.
    fn correct(&mut self, z: Pose2, r: Matrix3<f64>, inliers: usize, outliers: usize) -> Outcome {
        let Some((pose, covariance)) = self.state else {
            self.state = Some((z, r));
            self.candidate = None;
            return Outcome::Initialised { inliers, outliers };
        };
        let innovation = pose_difference(z, pose);
        let s = covariance + r;
        let Some(s_inv) = s.try_inverse() else { return Outcome::Nothing };
        if (innovation.transpose() * s_inv * innovation)[0] > self.params.gate {
            return self.disagree(z, r);
        }
        let k = covariance * s_inv;
        let step = k * innovation;
        let i_k = Matrix3::identity() - k;
        let covariance = symmetric(i_k * covariance * i_k.transpose() + k * r * k.transpose());
        self.state = Some((Pose2::new(pose.x + step.x, pose.y + step.y, wrap_angle(pose.theta + step.z)), covariance));
        self.candidate = None;
        Outcome::Corrected { inliers, outliers }
    }

    /// A measurement outside the gate: it starts or extends the candidate (see the module doc).
    fn disagree(&mut self, z: Pose2, r: Matrix3<f64>) -> Outcome {
        let agrees = self.candidate.is_some_and(|c| {
            let d = pose_difference(z, c.pose);
            (c.covariance + r).try_inverse().is_some_and(|inv| (d.transpose() * inv * d)[0] <= self.params.gate)
        });
        let count = if agrees { self.candidate.map_or(1, |c| c.count + 1) } else { 1 };
        if count >= self.params.reinit_after {
            self.state = Some((z, r));
            self.candidate = None;
            return Outcome::Reinitialised;
        }
        self.candidate = Some(Candidate { pose: z, covariance: r, count });
        Outcome::Rejected { count }
    }

    /// Range and bearing of each resolved observation, one after the other (needs a pose).
    fn single_updates(&mut self, seen: usize) -> Outcome {
        let Some((mut pose, mut covariance)) = self.state else { return Outcome::Nothing };
        let mut used = 0;
        for (at, o) in &self.resolved[..seen] {
            let Some((innovation, h)) = range_bearing(pose, *at, o) else { continue };
            let r = self.single_noise(o);
            let Some(s_inv) = (h * covariance * h.transpose() + r).try_inverse() else { continue };
            if (innovation.transpose() * s_inv * innovation)[0] > self.params.single_gate {
                continue;
            }
            let k = covariance * h.transpose() * s_inv;
            let step = k * innovation;
            let i_kh = Matrix3::identity() - k * h;
            covariance = symmetric(i_kh * covariance * i_kh.transpose() + k * r * k.transpose());
            pose = Pose2::new(pose.x + step.x, pose.y + step.y, wrap_angle(pose.theta + step.z));
            used += 1;
        }
        self.state = Some((pose, covariance));
        Outcome::Single { used }
    }
}

/// The innovation (observed − predicted range and bearing) of observation `o` of a landmark at
/// `at` from `pose`, and the measurement's Jacobian; `None` when the landmark is at the pose.
fn range_bearing(pose: Pose2, at: Vec2, o: &Observation) -> Option<(Vector2<f64>, Matrix2x3<f64>)> {
    let delta = at - pose.position();
    let range = delta.norm();
    if range < 1e-3 {
        return None;
    }
    let (r2, bearing) = (range * range, delta.y.atan2(delta.x) - pose.theta);
    let h = Matrix2x3::new(-delta.x / range, -delta.y / range, 0.0, delta.y / r2, -delta.x / r2, -1.0);
    Some((Vector2::new(o.distance - range, wrap_angle(o.bearing - bearing)), h))
}

/// `a − b` with the heading difference wrapped.
fn pose_difference(a: Pose2, b: Pose2) -> Vector3<f64> {
    Vector3::new(a.x - b.x, a.y - b.y, wrap_angle(a.theta - b.theta))
}

fn symmetric(m: Matrix3<f64>) -> Matrix3<f64> {
    (m + m.transpose()) * 0.5
}
