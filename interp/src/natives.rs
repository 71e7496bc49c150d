//! The native code an interpreted program may call: every `extern fn` and `extern component` of
//! the hal that the shipped programs use, looked up by the Rust path the `.nbh` declaration names.
//!
//! A native takes and returns canonical words (`reflect.rs`); the interpreter projects the
//! `.nbh` values onto them. Guarantees: a call runs exactly the Rust function generated code
//! calls, with the same argument values, so its result has the same bits; no allocation per
//! call; a native's signature is data ([`Shape`]s), so the loader refuses a declaration that does
//! not match it before anything runs.

use nbh_hal::body::{
    AttitudeEstimator, GaitEngine, GetupMotion, GoalieMotion, GoalieMotions, KickMotion, LegJoints, LegPose, Posture,
    RelaxMotion, Side,
};
use nbh_runtime::{Vec2, Vec3};

use crate::reflect::{Reflect, Shape, Word};

/// One instance of an `extern component`, as a layer holds it.
pub trait Component: Send {
    /// Calls method `method` with the canonical words of its arguments, one after the other, and
    /// writes the canonical words of its result to `out`.
    fn call(&mut self, method: usize, args: &[Word], out: &mut [Word]);
}

/// A native method's signature.
pub struct Method {
    pub name: &'static str,
    pub params: fn() -> Vec<Shape>,
    pub ret: fn() -> Shape,
}

/// An `extern component` the interpreter can instantiate.
pub struct NativeComponent {
    pub path: &'static str,
    /// The constructor's parameters.
    pub params: fn() -> Vec<Shape>,
    pub methods: &'static [Method],
    pub new: fn(&[Word]) -> Box<dyn Component>,
}

/// An `extern fn` the interpreter can call.
pub struct NativeFn {
    pub path: &'static str,
    pub params: fn() -> Vec<Shape>,
    pub ret: fn() -> Shape,
    pub call: fn(&[Word], &mut [Word]),
}

/// Reads the arguments `$t...` one after the other from `$words`.
macro_rules! args {
    ($words:expr; $($a:ident: $t:ty),*) => {
        let mut at = 0;
        $(
            let $a = <$t as Reflect>::take(&$words[at..]);
            at += <$t as Reflect>::WIDTH;
        )*
        let _ = at;
    };
}

macro_rules! components {
    ($($wrapper:ident($ty:ident) = $path:literal, new($($c:ident: $ct:ty),*) { $(fn $m:ident($($a:ident: $at:ty),*) -> $r:ty;)* })*) => {
        $(
            struct $wrapper($ty);
            impl Component for $wrapper {
                #[inline]
                fn call(&mut self, method: usize, args: &[Word], out: &mut [Word]) {
                    let mut i = 0;
                    $(
                        if method == i {
                            args!(args; $($a: $at),*);
                            self.0.$m($($a),*).put(out);
                            return;
                        }
                        i += 1;
                    )*
                    let _ = i;
                }
            }
        )*
        /// Every `extern component` the interpreter knows.
        pub const COMPONENTS: &[NativeComponent] = &[$(
            NativeComponent {
                path: $path,
                params: || vec![$(<$ct as Reflect>::shape()),*],
                methods: &[$(Method {
                    name: stringify!($m),
                    params: || vec![$(<$at as Reflect>::shape()),*],
                    ret: <$r as Reflect>::shape,
                }),*],
                new: |words| {
                    args!(words; $($c: $ct),*);
                    Box::new($wrapper($ty::new($($c),*)))
                },
            }
        ),*];
    };
}

components! {
    Attitude(AttitudeEstimator) = "nbh_hal::body::AttitudeEstimator", new(dt: f64) {
        fn step(acc: Vec2, gyro: Vec2) -> nbh_hal::body::Attitude;
    }
    Gait(GaitEngine) = "nbh_hal::body::GaitEngine", new(dt: f64) {
        fn step(target: Vec3, gaze: f64, gyro: Vec2) -> nbh_hal::body::GaitOutput;
    }
    Kick(KickMotion) = "nbh_hal::body::KickMotion", new(dt: f64) {
        fn step(trigger: bool, leg: Side, strength: f64, yaw: f64) -> nbh_hal::body::MotionOutput;
    }
    Getup(GetupMotion) = "nbh_hal::body::GetupMotion", new(dt: f64) {
        fn step(trigger: bool, posture: Posture) -> nbh_hal::body::MotionOutput;
    }
    Goalie(GoalieMotions) = "nbh_hal::body::GoalieMotions", new(dt: f64) {
        fn step(trigger: bool, motion: GoalieMotion) -> nbh_hal::body::MotionOutput;
    }
    Relax(RelaxMotion) = "nbh_hal::body::RelaxMotion", new(dt: f64) {
        fn step(falling: bool) -> nbh_hal::body::MotionOutput;
    }
}

macro_rules! functions {
    ($($f:path = $path:literal ($($a:ident: $at:ty),*) -> $r:ty;)*) => {
        /// Every `extern fn` the interpreter knows.
        pub const FUNCTIONS: &[NativeFn] = &[$(
            NativeFn {
                path: $path,
                params: || vec![$(<$at as Reflect>::shape()),*],
                ret: <$r as Reflect>::shape,
                call: |args, out| {
                    args!(args; $($a: $at),*);
                    $f($($a),*).put(out);
                },
            }
        ),*];
    };
}

functions! {
    nbh_hal::body::kinematics::leg_to_joints = "nbh_hal::body::kinematics::leg_to_joints" (pose: LegPose, side: Side) -> LegJoints;
    nbh_hal::body::kinematics::joints_to_leg = "nbh_hal::body::kinematics::joints_to_leg" (joints: LegJoints) -> LegPose;
}

/// The native component at `path`.
pub fn component(path: &str) -> Option<&'static NativeComponent> {
    COMPONENTS.iter().find(|c| c.path == path)
}

/// The native function at `path`.
pub fn function(path: &str) -> Option<&'static NativeFn> {
    FUNCTIONS.iter().find(|f| f.path == path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_native_component_gives_what_the_hal_gives() {
        let native = component("nbh_hal::body::GaitEngine").expect("known");
        let mut interpreted = (native.new)(&[0.012f64.to_bits()]);
        let mut direct = GaitEngine::new(0.012);
        let mut args = [0; 6];
        Vec3::new(0.2, 0.0, 0.1).put(&mut args);
        0.3f64.put(&mut args[3..]);
        Vec2::new(0.01, -0.02).put(&mut args[4..]);
        let mut out = vec![0; <nbh_hal::body::GaitOutput as Reflect>::WIDTH];
        for _ in 0..50 {
            interpreted.call(0, &args, &mut out);
            let want = direct.step(Vec3::new(0.2, 0.0, 0.1), 0.3, Vec2::new(0.01, -0.02));
            let mut words = vec![0; out.len()];
            want.put(&mut words);
            assert_eq!(out, words);
        }
        assert_eq!((native.methods[0].params)().len(), 3);
        assert!(function("nbh_hal::body::kinematics::leg_to_joints").is_some());
        assert!(component("nbh_hal::body::Nothing").is_none());
    }
}
