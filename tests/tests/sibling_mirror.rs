//! Mirrors bound to a sibling's actuator see the sibling's value of the same tick
//! (docs/language.md §9.3, §14): `compiler/tests/codegen/sibling_mirror.nbh`, compiled by
//! `nbh-behaviors`' build script.

use nbh_behaviors::codegen_cases::sibling_mirror::p::{Inputs, Outputs, Robot};
use nbh_runtime::program::Program;

#[test]
fn legs_output_the_trunks_targets_of_the_same_tick() {
    let mut robot = Robot::new();
    let mut out = Outputs::default();
    // A command that changes every tick: a value held from the previous tick would differ.
    for n in 0..12u32 {
        let command = f64::from(n * n) * 0.5 - 3.0;
        robot.step(&Inputs { command }, &mut out, None);
        // The trunk writes legs = 2·command and lift = [command, −command] (τ 1, α 1).
        assert_eq!(robot.body__trunk__skills.a_legs, 2.0 * command, "tick {n}");
        // left: pose + lift.x, right: pose + lift.y, both of this tick.
        assert_eq!(out.goal, [3.0 * command, command], "tick {n}");
    }
    assert_eq!(robot.tick(), 12);
}

#[test]
fn the_mirrored_sibling_acts_first_although_declared_after() {
    // `left` is the first part of `Body` and `trunk` the second: with declaration order alone,
    // `left` would read the trunk's actuator of the previous tick (0 at tick 0).
    let mut robot = Robot::new();
    let mut out = Outputs::default();
    robot.step(&Inputs { command: 1.0 }, &mut out, None);
    assert_eq!(robot.body__left__skills.s_pose, 2.0);
    assert_eq!(robot.body__left__skills.s_lift.x, 1.0);
    assert_eq!(robot.body__right__skills.s_lift.y, -1.0);
    assert_eq!(out.goal, [3.0, 1.0]);
}
