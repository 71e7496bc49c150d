//! Two-point triangulation: the robot's pose from two distinct landmarks seen at distance and
//! bearing, with the pose's information matrix and a confidence.
//!
//! The two distances put the robot on both circles about the landmarks: two points, mirror
//! images across the line through the landmarks (one bearing and distance alone leave a rotation
//! about the landmark; two bearings alone a circle through both). The bearings decide: the
//! observed turn from the first landmark to the second, `b₂ − b₁`, has the same sign only at the
//! right point. When noise keeps the circles from meeting, the point on the line between them
//! (where they come closest) is taken. The heading is the circular mean of what each bearing
//! says. Two Gauss–Newton steps then fit (x, y, θ) to all four measurements weighted by the noise
//! model ([`Noise`]), since the bearings are more precise than the distances, and the weighted
//! normal matrix `JᵀWJ` at the result is the hypothesis' information.
//!
//! Confidence: the product of the observations' confidences times `|sin γ|`, γ the angle between
//! the landmarks at the robot, so pairs nearly in line with the robot (γ near 0 or π, where the
//! circles cross at a glancing angle) count little.
//!
//! Guarantees: pure, no allocation; exact observations give the exact pose (up to rounding);
//! `None` for coincident landmarks, non-finite input or a zero distance.

use nalgebra::{Matrix3, Vector3};
use nbh_runtime::builtins::wrap_angle;
use nbh_runtime::{Pose2, Vec2};

use crate::observe::{Noise, Observation};

/// One pose hypothesis from a pair of observations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hypothesis {
    pub pose: Pose2,
    /// Information (inverse covariance) of (x, y, θ) from the pair's four measurements.
    pub info: Matrix3<f64>,
    /// In [0, 1]: observation confidences × geometry.
    pub conf: f64,
    /// The two observations' indices in the update's list.
    pub pair: [u8; 2],
}

impl Default for Hypothesis {
    fn default() -> Self {
        Hypothesis { pose: Pose2::default(), info: Matrix3::zeros(), conf: 0.0, pair: [0, 0] }
    }
}

/// Gauss–Newton steps from the closed form (a second one moves a pose by millimetres where the
/// noise is centimetres; it would cost half the update).
const REFINE_STEPS: usize = 1;
/// Gauss–Newton steps are cut to this (m, or rad): far from the closed form, the linearisation of
/// a nearly degenerate pair is not to be trusted far.
const MAX_STEP: f64 = 1.0;

/// The two points at distances `da` from `a` and `db` from `b` (equal when the circles touch or
/// do not meet); `None` for coincident landmarks.
pub fn circle_points(a: Vec2, da: f64, b: Vec2, db: f64) -> Option<[Vec2; 2]> {
    let ab = b - a;
    let d = ab.norm();
    if d < 1e-6 {
        return None;
    }
    let u = ab / d;
    let along = (da * da - db * db + d * d) / (2.0 * d);
    let across = (da * da - along * along).max(0.0).sqrt();
    let normal = Vec2::new(-u.y, u.x);
    let foot = a + u * along;
    Some([foot + normal * across, foot - normal * across])
}

/// The pose hypothesis of observations `oa` of a landmark at `a` and `ob` of one at `b` (field
/// frame), with observation indices `pair`.
pub fn triangulate(
    a: Vec2,
    oa: &Observation,
    b: Vec2,
    ob: &Observation,
    noise: &Noise,
    pair: [u8; 2],
) -> Option<Hypothesis> {
    let finite = [a.x, a.y, b.x, b.y, oa.distance, oa.bearing, ob.distance, ob.bearing].iter().all(|v| v.is_finite());
    if !finite || oa.distance <= 0.0 || ob.distance <= 0.0 {
        return None;
    }
    let points = circle_points(a, oa.distance, b, ob.distance)?;
    // Directions of the landmarks in the robot frame; `cross(ua, ub)` is sin(b₂ − b₁).
    let (ua, ub) = (unit(oa.bearing), unit(ob.bearing));
    let seen_turn = cross(ua, ub);
    // At the right point the landmarks lie in the same turning order; the mirror point has the
    // opposite one (the candidates' crosses have opposite signs).
    let p = if cross(a - points[0], b - points[0]) * seen_turn >= 0.0 { points[0] } else { points[1] };
    // The heading turns each robot-frame direction into the field direction from `p`:
    // e^{iθ} = f · conj(u), summed over both landmarks.
    let (fa, fb) = ((a - p).normalize(), (b - p).normalize());
    let heading = (cross(ua, fa) + cross(ub, fb)).atan2(fa.dot(&ua) + fb.dot(&ub));
    let mut pose = Pose2::from_position(p, heading);
    let measured = [(a, oa, ua), (b, ob, ub)];
    // The information of the last step's linearisation: the pose moved by less than the noise.
    let mut info = Matrix3::zeros();
    for _ in 0..REFINE_STEPS {
        let gradient;
        (info, gradient) = normal_equations(pose, &measured, noise);
        let Some(step) = info.try_inverse().map(|inv| inv * gradient) else { break };
        if !step.iter().all(|v| v.is_finite()) {
            break;
        }
        let step = step * (MAX_STEP / step.amax()).min(1.0);
        pose = Pose2::new(pose.x + step.x, pose.y + step.y, wrap_angle(pose.theta + step.z));
    }
    Some(Hypothesis { pose, info, conf: (oa.conf * ob.conf * seen_turn.abs()).clamp(0.0, 1.0), pair })
}

/// `JᵀWJ` and `JᵀW r` of the range and bearing residuals at `pose` of observations (landmark,
/// observation, the observation's unit direction in the robot frame).
fn normal_equations(
    pose: Pose2,
    measured: &[(Vec2, &Observation, Vec2)],
    noise: &Noise,
) -> (Matrix3<f64>, Vector3<f64>) {
    let (mut info, mut gradient) = (Matrix3::zeros(), Vector3::zeros());
    let (s, c) = pose.theta.sin_cos();
    for &(landmark, o, u) in measured {
        let delta = landmark - pose.position();
        let range = delta.norm().max(1e-6);
        let range_row = Vector3::new(-delta.x / range, -delta.y / range, 0.0);
        let bearing_row = Vector3::new(delta.y / (range * range), -delta.x / (range * range), -1.0);
        let range_residual = o.distance - range;
        // The observed direction in the field frame, and its angle from the predicted one.
        let seen = Vec2::new(c * u.x - s * u.y, s * u.x + c * u.y);
        let bearing_residual = cross(delta, seen).atan2(delta.dot(&seen));
        let (wr, wb) = (noise.range_sigma(o.distance).powi(-2), noise.bearing.powi(-2));
        info += range_row * range_row.transpose() * wr + bearing_row * bearing_row.transpose() * wb;
        gradient += range_row * (wr * range_residual) + bearing_row * (wb * bearing_residual);
    }
    (info, gradient)
}

fn unit(angle: f64) -> Vec2 {
    let (s, c) = angle.sin_cos();
    Vec2::new(c, s)
}

/// The z component of `a × b`: |a| |b| sin of the angle from `a` to `b`.
fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Landmark;

    /// What a robot at `pose` sees of a landmark at `at`, exactly.
    pub(crate) fn seen(pose: Pose2, at: Vec2) -> Observation {
        let d = at - pose.position();
        Observation {
            landmark: Landmark::CentreMark,
            distance: d.norm(),
            bearing: wrap_angle(d.y.atan2(d.x) - pose.theta),
            conf: 1.0,
        }
    }

    fn close(a: Pose2, b: Pose2, tolerance: f64) -> bool {
        (a.x - b.x).abs() < tolerance
            && (a.y - b.y).abs() < tolerance
            && wrap_angle(a.theta - b.theta).abs() < tolerance
    }

    #[test]
    fn exact_observations_give_the_exact_pose_over_a_grid_on_both_sides_of_the_landmarks() {
        // The two posts of the +x goal of today's field: poses on either side of their line are
        // each other's mirror images by distance, and only the bearings tell them apart.
        let (a, b) = (Vec2::new(4.5, -1.35), Vec2::new(4.5, 1.35));
        let noise = Noise::default();
        let mut tested = [0, 0];
        for i in -9..=12 {
            for j in -6..=6 {
                for k in 0..8 {
                    let truth =
                        Pose2::new(0.5 * f64::from(i), 0.5 * f64::from(j), wrap_angle(0.8 * f64::from(k) - 3.0));
                    let p = truth.position();
                    // On the line through the landmarks the two points coincide: nothing to decide.
                    if (p.x - 4.5).abs() < 1e-9 || (p - a).norm() < 0.1 || (p - b).norm() < 0.1 {
                        continue;
                    }
                    let h = triangulate(a, &seen(truth, a), b, &seen(truth, b), &noise, [0, 1]).expect("hypothesis");
                    assert!(close(h.pose, truth, 1e-9), "{truth:?}: got {:?}", h.pose);
                    let mirror = circle_points(a, (a - p).norm(), b, (b - p).norm()).unwrap();
                    assert!(mirror.iter().any(|m| (m - p).norm() < 1e-9) && (mirror[0] - mirror[1]).norm() > 1e-6);
                    tested[usize::from(p.x > 4.5)] += 1;
                }
            }
        }
        assert!(tested[0] > 1000 && tested[1] > 30, "both sides of the posts' line: {tested:?}");
    }

    #[test]
    fn the_mirror_solution_is_refused_by_the_bearings() {
        let (a, b) = (Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.0));
        let noise = Noise::default();
        for truth in [Pose2::new(1.0, 1.5, -1.2), Pose2::new(1.0, -1.5, 1.2)] {
            let (oa, ob) = (seen(truth, a), seen(truth, b));
            let h = triangulate(a, &oa, b, &ob, &noise, [0, 1]).unwrap();
            assert!(close(h.pose, truth, 1e-9), "{truth:?}: got {:?}", h.pose);
            // The same distances with the bearings' order reversed name the mirror image.
            let (ma, mb) = (Observation { bearing: -oa.bearing, ..oa }, Observation { bearing: -ob.bearing, ..ob });
            let m = triangulate(a, &ma, b, &mb, &noise, [0, 1]).unwrap();
            assert!(close(m.pose, Pose2::new(truth.x, -truth.y, -truth.theta), 1e-9), "mirror: {:?}", m.pose);
        }
    }

    #[test]
    fn pairs_in_line_with_the_robot_get_little_confidence_and_coincident_ones_none() {
        let noise = Noise::default();
        let (a, b) = (Vec2::new(2.0, 0.0), Vec2::new(4.0, 0.1));
        let behind = Pose2::new(0.0, 0.0, 0.0);
        let side = Pose2::new(3.0, -1.0, 1.57);
        let h_line = triangulate(a, &seen(behind, a), b, &seen(behind, b), &noise, [0, 1]).unwrap();
        let h_side = triangulate(a, &seen(side, a), b, &seen(side, b), &noise, [0, 1]).unwrap();
        assert!(h_line.conf < 0.05 && h_side.conf > 0.7, "{} {}", h_line.conf, h_side.conf);
        assert!(triangulate(a, &seen(side, a), a, &seen(side, a), &noise, [0, 1]).is_none());
    }

    #[test]
    fn distances_whose_circles_do_not_meet_still_give_a_pose_near_the_truth() {
        let noise = Noise::default();
        let (a, b) = (Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.0));
        let truth = Pose2::new(-3.0, 0.3, 0.2);
        // Nearly in line with the landmarks, the far distance 5 % long: one circle holds the other.
        let (oa, mut ob) = (seen(truth, a), seen(truth, b));
        ob.distance *= 1.05;
        assert!(ob.distance - oa.distance > (b - a).norm(), "the circles do not meet");
        let h = triangulate(a, &oa, b, &ob, &noise, [0, 1]).unwrap();
        let error = (h.pose.position() - truth.position()).norm();
        assert!(error < 0.5 && wrap_angle(h.pose.theta - truth.theta).abs() < 0.1, "{:?}", h.pose);
        assert!(h.info.determinant() > 0.0 && h.conf < 0.1);
    }
}
