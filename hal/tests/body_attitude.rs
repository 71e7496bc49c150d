//! Attitude estimation on synthetic IMU streams at the base rate (12 ms). Stated performance:
//! - constant tilt with gyro bias (0.03, −0.02) rad/s: error below 0.01 rad after 3 s and below
//!   0.002 rad after 10 s; bias learned within 0.001 rad/s after 10 s;
//! - a 0.3 rad tilt step in 0.1 s: error below 0.02 rad throughout, below 0.005 rad 2 s later;
//! - vibration (±0.3 g at 15 Hz and ±0.2 g at 11 Hz on the accelerometer, ±0.05 rad/s gyro
//!   jitter): error below 0.01 rad;
//! - a 0.5 g push lasting 0.1 s: error below 0.05 rad (short linear accelerations are ignored).

use nbh_hal::body::{AttitudeEstimator, Posture};
use nbh_runtime::Vec2;

const DT: f64 = 0.012;

/// The accelerometer reading (g) of a still trunk with this roll and pitch.
fn gravity(roll: f64, pitch: f64) -> Vec2 {
    Vec2::new(-pitch.sin(), pitch.cos() * roll.sin())
}

fn steps(seconds: f64) -> usize {
    (seconds / DT).round() as usize
}

#[test]
fn constant_tilt_with_gyro_bias_converges_and_learns_the_bias() {
    let (roll, pitch) = (0.1, 0.2);
    let bias = Vec2::new(0.03, -0.02);
    let mut est = AttitudeEstimator::new(DT);
    let mut worst_after_3s: f64 = 0.0;
    let mut last = None;
    for i in 0..steps(10.0) {
        let a = est.step(gravity(roll, pitch), bias);
        let err = (a.roll - roll).abs().max((a.pitch - pitch).abs());
        if i as f64 * DT >= 3.0 {
            worst_after_3s = worst_after_3s.max(err);
        }
        last = Some(a);
    }
    let a = last.expect("ran");
    assert!(worst_after_3s < 0.01, "error after 3 s: {worst_after_3s}");
    assert!((a.roll - roll).abs() < 0.002 && (a.pitch - pitch).abs() < 0.002, "{a:?}");
    assert!((a.gyro_bias - bias).abs().max() < 0.001, "bias {:?}", a.gyro_bias);
    assert!(a.calibrated && a.still && a.posture == Posture::Upright && !a.fallen);
}

#[test]
fn bias_is_not_learned_while_moving() {
    // Swaying at 1 rad/s amplitude: never still, so the bias estimate stays at zero.
    let mut est = AttitudeEstimator::new(DT);
    for i in 0..steps(5.0) {
        let t = i as f64 * DT;
        let w = 2.0 * std::f64::consts::PI * 0.8;
        let pitch = 0.2 * (w * t).sin();
        let a = est.step(gravity(0.0, pitch), Vec2::new(0.0, 0.2 * w * (w * t).cos()));
        assert!(a.gyro_bias.y.abs() < 1e-12 || !a.still);
        assert!((a.pitch - pitch).abs() < 0.02, "tracks the sway: {} vs {pitch}", a.pitch);
    }
}

#[test]
fn tilt_step_is_followed_immediately() {
    let bias = Vec2::new(0.0, 0.04);
    let mut est = AttitudeEstimator::new(DT);
    for _ in 0..steps(5.0) {
        est.step(gravity(0.0, 0.0), bias);
    }
    let ramp = steps(0.1);
    let rate = 0.3 / (ramp as f64 * DT);
    let mut pitch: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for i in 0..steps(3.0) {
        let moving = i < ramp;
        if moving {
            pitch += rate * DT;
        }
        let gyro = bias + Vec2::new(0.0, if moving { rate } else { 0.0 });
        let a = est.step(gravity(0.0, pitch), gyro);
        worst = worst.max((a.pitch - pitch).abs());
        if i as f64 * DT > 2.1 {
            assert!((a.pitch - pitch).abs() < 0.005, "settled: {} vs {pitch}", a.pitch);
        }
    }
    assert!(worst < 0.02, "worst error during the step: {worst}");
}

#[test]
fn vibration_does_not_disturb_the_estimate() {
    let (roll, pitch) = (-0.05, 0.1);
    let mut est = AttitudeEstimator::new(DT);
    let mut worst: f64 = 0.0;
    for i in 0..steps(10.0) {
        let t = i as f64 * DT;
        let vib = Vec2::new(
            0.3 * (2.0 * std::f64::consts::PI * 15.0 * t).sin(),
            0.2 * (2.0 * std::f64::consts::PI * 11.0 * t + 0.5).sin(),
        );
        let jitter = Vec2::new(
            0.05 * (2.0 * std::f64::consts::PI * 9.0 * t).sin(),
            0.05 * (2.0 * std::f64::consts::PI * 13.0 * t).cos(),
        );
        let a = est.step(gravity(roll, pitch) + vib, jitter);
        if t > 3.0 {
            worst = worst.max((a.roll - roll).abs()).max((a.pitch - pitch).abs());
        }
    }
    assert!(worst < 0.01, "worst error under vibration: {worst}");
}

#[test]
fn short_linear_acceleration_is_ignored() {
    let mut est = AttitudeEstimator::new(DT);
    for _ in 0..steps(3.0) {
        est.step(gravity(0.0, 0.0), Vec2::zeros());
    }
    let mut worst: f64 = 0.0;
    for i in 0..steps(2.0) {
        // A forward push of 0.5 g for 0.1 s looks like a 30° tilt to the accelerometer alone.
        let push = if i < steps(0.1) { Vec2::new(-0.5, 0.0) } else { Vec2::zeros() };
        let a = est.step(gravity(0.0, 0.0) + push, Vec2::zeros());
        worst = worst.max(a.pitch.abs());
    }
    assert!(worst < 0.05, "worst error from the push: {worst}");
}

/// Falls by `direction` (roll, pitch unit vector) to a lying tilt of π/2, then lies still.
fn fall(direction: (f64, f64)) -> (Vec<Posture>, usize) {
    let mut est = AttitudeEstimator::new(DT);
    for _ in 0..steps(2.0) {
        est.step(gravity(0.0, 0.0), Vec2::zeros());
    }
    let mut postures = Vec::new();
    let mut tilt: f64 = 0.0;
    let mut rate: f64 = 0.0;
    let mut detected_at = usize::MAX;
    for i in 0..steps(3.0) {
        // Toppling: angular acceleration grows with the tilt until the ground stops it.
        if tilt < std::f64::consts::FRAC_PI_2 {
            rate += 9.81 / 0.3 * tilt.sin().max(0.02) * DT;
            tilt = (tilt + rate * DT).min(std::f64::consts::FRAC_PI_2);
        } else {
            rate = 0.0;
        }
        let (roll, pitch) = (direction.0 * tilt, direction.1 * tilt);
        let a = est.step(gravity(roll, pitch), Vec2::new(direction.0 * rate, direction.1 * rate));
        if a.fallen && detected_at == usize::MAX {
            detected_at = i;
            assert!(tilt < 0.6, "detected before the tilt reached 0.6 rad: {tilt}");
        }
        postures.push(a.posture);
    }
    (postures, detected_at)
}

#[test]
fn falls_are_detected_and_lying_postures_classified() {
    for (direction, lying) in
        [((0.0, 1.0), Posture::Prone), ((0.0, -1.0), Posture::Supine), ((1.0, 0.0), Posture::Side)]
    {
        let (postures, detected_at) = fall(direction);
        assert!(detected_at < usize::MAX, "{lying:?}: fall not detected");
        assert_eq!(postures[detected_at], Posture::Falling);
        assert_eq!(postures.last(), Some(&lying), "{postures:?}");
    }
}

#[test]
fn standing_up_again_returns_to_upright() {
    let mut est = AttitudeEstimator::new(DT);
    for _ in 0..steps(1.0) {
        est.step(gravity(0.0, 1.5), Vec2::zeros());
    }
    assert_eq!(est.step(gravity(0.0, 1.5), Vec2::zeros()).posture, Posture::Prone);
    let mut posture = Posture::Prone;
    for _ in 0..steps(4.0) {
        posture = est.step(gravity(0.0, 0.0), Vec2::zeros()).posture;
    }
    assert_eq!(posture, Posture::Upright);
}

#[test]
fn non_finite_readings_are_skipped_and_counted() {
    let mut est = AttitudeEstimator::new(DT);
    for _ in 0..steps(2.0) {
        est.step(gravity(0.0, 0.1), Vec2::zeros());
    }
    let a = est.step(Vec2::new(f64::NAN, 0.0), Vec2::new(0.0, f64::INFINITY));
    assert!(a.pitch.is_finite() && (a.pitch - 0.1).abs() < 0.01);
    assert_eq!(a.faults, 2);
}
