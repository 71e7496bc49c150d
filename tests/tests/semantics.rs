//! Semantics of generated code (semantics.md §1–7), with hand-computed expected values.
//!
//! The programs are `compiler/tests/codegen/*.nbh`, compiled by `nbh-behaviors`' build script.

use nbh_behaviors::codegen_cases::{
    blending, inhibition, master_slave, part_arrays, pass_through, rates, reductions, timers,
};
use nbh_runtime::program::Program;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn inhibition_full_partial_and_chains() {
    let mut robot = inhibition::inhibition::Robot::new();
    let mut out = inhibition::inhibition::Outputs::default();
    // â = (A .6, B .9, C 1, D .8); A > B > C expands to A→B, A→C, B→C; and B→D.
    let inputs = inhibition::inhibition::Inputs { desired: [0.6, 0.9, 1.0, 0.8] };
    robot.step(&inputs, &mut out, None);
    let l = &robot.arbiter__main;
    assert!(close(l.alpha_A, 0.6));
    assert!(close(l.alpha_B, 0.3), "partial inhibition: max(0, .9 - .6)");
    assert!(close(l.alpha_C, 0.1), "chain: min(max(0, 1 - .6), max(0, 1 - .9))");
    assert!(close(l.alpha_D, 0.0), "fully inhibited: .8 - .9 < 0");
    // Blending from 0 with τ = 1: Σ α g = .6·1 + .3·2 + .1·3.
    assert!(close(l.a_out, 1.5), "{}", l.a_out);
    // A fully active silences the whole chain.
    let inputs = inhibition::inhibition::Inputs { desired: [1.0, 1.0, 1.0, 0.0] };
    robot.step(&inputs, &mut out, None);
    let l = &robot.arbiter__main;
    assert_eq!((l.alpha_A, l.alpha_B, l.alpha_C), (1.0, 0.0, 0.0));
    // Desired activations are clamped to [0, 1] (and NaN counts as 0).
    let inputs = inhibition::inhibition::Inputs { desired: [7.0, -3.0, f64::NAN, 0.25] };
    robot.step(&inputs, &mut out, None);
    let l = &robot.arbiter__main;
    assert_eq!((l.desired_A, l.desired_B, l.desired_C, l.alpha_D), (1.0, 0.0, 0.0, 0.25));
}

#[test]
fn blending_with_several_writers_and_gains() {
    use blending::Mode;
    let mut robot = blending::blending::Robot::new();
    let mut out = blending::blending::Outputs::default();
    let both = blending::blending::Inputs { level: [0.5, 1.0, 0.0] };
    robot.step(&both, &mut out, None);
    let l = &robot.blender__main;
    // speed: 0 + τ .5·α .5·(1 − 0) + τ .25·α 1·(3 − 0) = .25 + .75
    assert!(close(l.a_speed, 1.0), "{}", l.a_speed);
    // target: [0,0] + 1·.5·[1,0] + .5·1·[0,2]
    assert!(close(l.a_target.x, 0.5) && close(l.a_target.y, 1.0));
    // Discrete: the strongest writer (Fast, α 1) wins.
    assert_eq!(l.a_mode, Mode::Kick);
    robot.step(&both, &mut out, None);
    let l = &robot.blender__main;
    // Both writers against the same previous value 1: 1 + .25·(1 − 1) + .25·(3 − 1)
    assert!(close(l.a_speed, 1.5), "{}", l.a_speed);
    // Nobody reaches α ≥ .5: default for `mode`, previous value for the `hold` actuator.
    let weak = blending::blending::Inputs { level: [0.45, 0.4, 0.0] };
    robot.step(&weak, &mut out, None);
    let l = &robot.blender__main;
    assert_eq!(l.a_mode, Mode::Idle);
    assert_eq!(l.a_held, Mode::Kick);
    // Ties go to the first writer in declaration order.
    let tie = blending::blending::Inputs { level: [0.7, 0.7, 0.7] };
    robot.step(&tie, &mut out, None);
    let l = &robot.blender__main;
    assert_eq!(l.a_mode, Mode::Walk);
    assert_eq!(l.a_held, Mode::Walk);
}

fn rates_run(ticks: u64, command: impl Fn(u64) -> f64) -> (rates::rates::Robot, Vec<f64>) {
    let mut robot = rates::rates::Robot::new();
    let mut out = rates::rates::Outputs::default();
    let mut sent = Vec::new();
    for n in 0..ticks {
        let inputs = rates::rates::Inputs { sample: n as f64, flag: n % 2 == 1, top_command: command(n) };
        robot.step(&inputs, &mut out, None);
        sent.push(out.command);
    }
    (robot, sent)
}

#[test]
fn subsampling_at_f2_and_f3() {
    // Leaf 12 ms (every tick), mid 24 ms (f = 2), top 72 ms (f = 3 of mid).
    for ticks in 1..=13u64 {
        let (robot, _) = rates_run(ticks, |_| 0.0);
        assert_eq!(robot.top__mid__leaf__fast.s_steps as u64, ticks);
        assert_eq!(robot.top__mid__mid.s_steps as u64, ticks.div_ceil(2));
        assert_eq!(robot.top__top.s_steps as u64, ticks.div_ceil(6));
        assert_eq!(robot.tick(), ticks);
    }
}

#[test]
fn every_aggregate_over_the_lower_layers_steps() {
    // After ticks 0..=2 the mid layer stepped at 0 and 2; its window at tick 2 is ticks 1 and 2
    // (samples 1 and 2; flag true at odd ticks).
    let (robot, _) = rates_run(3, |_| 0.0);
    let m = &robot.top__mid__mid;
    assert_eq!((m.s_mean_x, m.s_min_x, m.s_max_x, m.s_sum_x, m.s_first_x, m.s_last_x), (1.5, 1.0, 2.0, 3.0, 1.0, 2.0));
    assert!(m.s_any_f && !m.s_all_f);
    assert_eq!(m.s_leaf_steps, 3);
    // Top at tick 6 averages mid's means at ticks 2, 4, 6: 1.5, 3.5, 5.5.
    let (robot, _) = rates_run(7, |_| 0.0);
    assert!(close(robot.top__top.s_mean_of_means, 3.5), "{}", robot.top__top.s_mean_of_means);
    assert_eq!(robot.top__top.s_mid_steps, 4);
}

#[test]
fn mirrors_sample_and_hold_and_decisions_reach_the_joints_in_the_same_tick() {
    // The command changes every tick, but the top layer only decides at ticks 0, 6, 12.
    let (_, sent) = rates_run(13, |n| 100.0 + n as f64);
    assert_eq!(sent[0], 100.0, "a top-layer decision reaches the physical output in the same tick");
    assert!(sent[1..6].iter().all(|v| *v == 100.0), "held between top steps: {sent:?}");
    assert_eq!(sent[6], 106.0);
    assert_eq!(sent[12], 112.0);
}

#[test]
fn non_finite_values_never_reach_a_physical_actuator() {
    let (robot, sent) = rates_run(9, |n| if n >= 6 { f64::NAN } else { 5.0 });
    assert!(sent.iter().all(|v| v.is_finite()), "{sent:?}");
    assert_eq!(sent[8], 5.0, "the previous value is held");
    // NaN decided at tick 6 reaches the leaf at ticks 6, 7 and 8.
    assert_eq!(robot.faults(), 3);
}

#[test]
fn masters_and_slaves_share_the_activation_of_the_same_tick() {
    let mut robot = master_slave::p::Robot::new();
    let mut out = master_slave::p::Outputs::default();
    robot.step(&master_slave::p::Inputs::default(), &mut out, None);
    assert_eq!(robot.body__trunk__skills.alpha_Walk, 1.0);
    assert_eq!(robot.body__left__skills.alpha_Walk, 1.0, "slave in the first tick");
    assert_eq!(robot.body__right__skills.alpha_Stand, 1.0);
    // pitch: writers Walk (target .2·side) and Stand (0), both α 1, τ 1, from 0.
    assert!(close(robot.body__left__skills.a_pitch, -0.2));
    assert!(close(robot.body__right__skills.a_pitch, 0.2));
}

#[test]
fn timers_hysteresis_and_prev() {
    let mut robot = timers::timers::Robot::new();
    let mut out = timers::timers::Outputs::default();
    // The layer runs every 24 ms = every 2nd tick; feed steps at ticks 0, 2, 4, ...
    let steps = [(true, 0.5), (true, 0.8), (true, 0.5), (false, 0.2), (true, 0.9)];
    let mut seen = Vec::new();
    for (on, x) in steps {
        for _ in 0..2 {
            robot.step(&timers::timers::Inputs { go: on, level: x }, &mut out, None);
        }
        let l = &robot.clock__main;
        seen.push((l.s_on_for, l.s_high, l.a_t, l.a_last_t, l.s_back1, l.s_back3));
    }
    let dt = 0.024;
    // since(on): 0 at the first step it holds, then whole steps of 24 ms; 0 when false.
    assert_eq!(seen.iter().map(|s| s.0).collect::<Vec<_>>(), vec![0.0, dt, 2.0 * dt, 0.0, 0.0]);
    // hysteresis(x, .3, .7): starts false, up above .7, holds in between, down below .3.
    assert_eq!(seen.iter().map(|s| s.1).collect::<Vec<_>>(), vec![false, true, true, false, true]);
    // active_time of Run (targets see the timer after this step's update).
    assert_eq!(seen[0].2, 0.0);
    assert!(close(seen[1].2, dt) && close(seen[2].2, 2.0 * dt));
    // prev(t): t of the previous step.
    assert!(close(seen[2].3, dt));
    // Inactive at step 4: targets not evaluated, t holds; prev(x) and prev(x, 3) from init 0.
    assert!(close(seen[3].2, 2.0 * dt));
    assert_eq!((seen[0].4, seen[0].5), (0.0, 0.0));
    assert_eq!((seen[3].4, seen[3].5), (0.5, 0.5));
    assert_eq!((seen[4].4, seen[4].5), (0.2, 0.8));
}

#[test]
fn timers_run_whatever_the_operators_around_them_skip() {
    let mut robot = timers::timers::Robot::new();
    let mut out = timers::timers::Outputs::default();
    // `go` and `level` per 24 ms step.
    let seen = [false, false, true, true, true, false, false, false, false];
    let level = [0.9, 0.9, 0.9, 0.9, 0.9, 0.2, 0.2, 0.2, 0.2];
    let (mut grace, mut branch) = (Vec::new(), Vec::new());
    for (on, x) in seen.into_iter().zip(level) {
        for _ in 0..2 {
            robot.step(&timers::timers::Inputs { go: on, level: x }, &mut out, None);
        }
        grace.push(robot.clock__main.s_grace);
        branch.push(robot.clock__main.s_branch);
    }
    let dt = 0.024;
    // `on || since(!on) < 0.05`: the timer runs while `on` holds too, so after the second loss
    // it starts from 0 again (a skipped timer would resume at 0.072 s and read false at once).
    assert_eq!(grace, [true, true, true, true, true, true, true, true, false]);
    // `if on { since(x > 0.5) } else { 0.0 }`: the timer counts from step 0, not from the first
    // step its branch is taken.
    let want = [0.0, 0.0, 2.0 * dt, 3.0 * dt, 4.0 * dt, 0.0, 0.0, 0.0, 0.0];
    assert!(branch.iter().zip(want).all(|(g, w)| close(*g, w)), "{branch:?}");
}

/// The column `name` of layer `layer` of a recorded trace, oldest row first.
fn trace_column(trace: &nbh_runtime::trace::TraceRecorder, layer: usize, name: &str) -> Vec<f64> {
    use nbh_runtime::trace::TraceTable;
    let column = (0..trace.column_count(layer))
        .find(|&c| trace.column(layer, c).0 == name)
        .unwrap_or_else(|| panic!("no column `{name}` in layer {}", trace.layer_path(layer)));
    (0..trace.row_count(layer)).map(|r| trace.row_at(layer, r).1[column]).collect()
}

/// Equal values, NaN equal to NaN (an inactive behavior's target column).
fn same(got: &[f64], want: &[f64]) -> bool {
    got.len() == want.len() && got.iter().zip(want).all(|(g, w)| (g.is_nan() && w.is_nan()) || close(*g, *w))
}

#[test]
fn trace_target_columns_hold_what_the_behavior_wrote() {
    use blending::blending::{Inputs, Outputs, Robot, SCHEMA};
    let mut robot = Robot::new();
    let mut out = Outputs::default();
    let mut trace = nbh_runtime::trace::TraceRecorder::new(&SCHEMA, 16).expect("valid schema");
    // Slow and Fast active, Tie not; then only Slow; then Fast alone.
    for level in [[0.5, 1.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.3, 0.9]] {
        robot.step(&Inputs { level }, &mut out, Some(&mut trace));
    }
    let nan = f64::NAN;
    let col = |name: &str| trace_column(&trace, 0, name);
    assert!(same(&col("target.Slow.speed"), &[1.0, 1.0, nan]), "{:?}", col("target.Slow.speed"));
    assert!(same(&col("target.Slow.target.x"), &[1.0, 1.0, nan]));
    assert!(same(&col("target.Slow.target.y"), &[0.0, 0.0, nan]));
    assert!(same(&col("target.Fast.speed"), &[3.0, nan, 3.0]), "{:?}", col("target.Fast.speed"));
    assert!(same(&col("target.Fast.target.x"), &[0.0, nan, 0.0]));
    assert!(same(&col("target.Fast.target.y"), &[2.0, nan, 2.0]));
    // Enums are traced as their variant index: Idle 0, Walk 1, Kick 2.
    assert!(same(&col("target.Slow.mode"), &[1.0, 1.0, nan]));
    assert!(same(&col("target.Fast.held"), &[2.0, nan, 2.0]));
    assert!(same(&col("target.Tie.mode"), &[nan, nan, 0.0]), "{:?}", col("target.Tie.mode"));

    // Targets that change every step: `t <- active_time`, `last_t <- prev(t)` (layer at 24 ms,
    // so one row every second tick).
    use timers::timers::{Inputs as TInputs, Outputs as TOutputs, Robot as TRobot, SCHEMA as TSCHEMA};
    let mut robot = TRobot::new();
    let mut out = TOutputs::default();
    let mut trace = nbh_runtime::trace::TraceRecorder::new(&TSCHEMA, 32).expect("valid schema");
    for on in [true, true, true, false, true] {
        for _ in 0..2 {
            robot.step(&TInputs { go: on, level: 0.5 }, &mut out, Some(&mut trace));
        }
    }
    let dt = 0.024;
    let t = trace_column(&trace, 0, "target.Run.t");
    assert!(same(&t, &[0.0, dt, 2.0 * dt, nan, 0.0]), "{t:?}");
    // prev(t): the actuator after the previous step (it holds 2·dt while Run is inactive).
    let last = trace_column(&trace, 0, "target.Run.last_t");
    assert!(same(&last, &[0.0, 0.0, dt, nan, 2.0 * dt]), "{last:?}");
    // The actuator `t` is the column `t_`: `t` is every trace file's time column.
    assert!(same(&trace_column(&trace, 0, "t_"), &[0.0, dt, 2.0 * dt, 2.0 * dt, 0.0]));
}

#[test]
fn arrays_and_reductions_over_their_elements_in_index_order() {
    use reductions::Mate;
    let mut robot = reductions::reductions::Robot::new();
    let mut out = reductions::reductions::Outputs::default();
    let mate =
        |valid, t, n, ball: [f64; 2]| Mate { valid, t, n, ball: nbh_runtime::value::Vec2::new(ball[0], ball[1]) };
    let inputs = reductions::reductions::Inputs {
        mates: [mate(true, 1.0, 2, [1.0, 0.0]), mate(false, 0.2, 9, [0.0, 5.0]), mate(true, 3.0, -1, [0.0, 2.0])],
        own: 2.0,
    };
    robot.step(&inputs, &mut out, None);
    let l = &robot.team__tactics;
    // w = [1.0·0.5, −0.0 (invalid), 3.0·0.5]; against `init 0.0`, elements 0 and 2 grew.
    assert_eq!((l.s_w__0, l.s_w__1.to_bits(), l.s_w__2), (0.5, (-0.0f64).to_bits(), 1.5));
    assert_eq!((l.s_grew__0, l.s_grew__1, l.s_grew__2), (true, false, true));
    assert!(l.s_faster, "mate 0 is valid and 1.0 < 2.0");
    assert!(!l.s_every, "mate 2 is valid with n = -1");
    assert!(!l.s_none, "any over an empty range is false");
    assert_eq!(l.s_up, 2);
    assert_eq!(l.s_total, 2.0, "(0.5 + -0.0) + 1.5");
    assert_eq!(l.s_ints, 1, "2 + (-1), the invalid mate's 9 filtered out");
    assert_eq!((l.s_zipped.x, l.s_zipped.y), (0.5, 3.0), "0.5·[1, 0] + 1.5·[0, 2]");
    assert_eq!(l.s_lo, 0.2, "no filter: the invalid mate counts");
    assert_eq!(l.s_hi, 2);
    assert_eq!((l.s_near, l.s_far, l.s_most), (0, 2, 1));
    assert_eq!(out.flags, 1);
    assert_eq!((out.counts.x, out.counts.y, out.counts.z), (2.0, 2.0, 2.0));

    // Nobody valid, a NaN key first, ties: the empty results and the first of equal keys.
    let inputs = reductions::reductions::Inputs {
        mates: [mate(false, f64::NAN, 4, [1.0, 1.0]), mate(false, 0.2, 4, [0.0, 0.0]), mate(false, 0.2, 1, [0.0, 0.0])],
        own: 2.0,
    };
    robot.step(&inputs, &mut out, None);
    let l = &robot.team__tactics;
    assert!(l.s_every, "all over no element is true");
    assert!(!l.s_faster);
    assert_eq!((l.s_up, l.s_ints, l.s_hi, l.s_near), (0, 0, 0, -1), "count 0, sum 0, max 0, argmin -1");
    assert_eq!((l.s_zipped.x, l.s_zipped.y), (0.0, 0.0));
    assert_eq!(l.s_far, 1, "a NaN key is never chosen; the tie of 0.2 goes to the first");
    assert_eq!(l.s_most, 0, "the tie of n = 4 goes to the first");
    assert_eq!(l.s_lo, 0.2, "min as the built-in: a NaN gives the other value");
    // w = [-0.0; 3] now, against [0.5, -0.0, 1.5]: nothing grew.
    assert_eq!(out.counts.z, 0.0);
}

#[test]
fn part_and_actuator_arrays_are_ordinary_instances_per_element() {
    let mut robot = part_arrays::part_arrays::Robot::new();
    let mut out = part_arrays::part_arrays::Outputs::default();
    let inputs = part_arrays::part_arrays::Inputs { load: [1.0, 2.5, 0.5] };
    robot.step(&inputs, &mut out, None);
    let leg = &robot.leg__skills;
    // One joint is hot (2.5 > 2): Stand at α 0.5; the peak 2.5 does not reach Crouch's 3.
    assert_eq!((leg.s_hot, leg.s_peak, leg.s_middle), (1, 2.5, 2.5));
    assert_eq!((leg.alpha_Stand, leg.alpha_Crouch), (0.5, 0.0));
    // angle[k] = 0 + τ 0.5 · α 0.5 · (0.1 k + 2.5): one actuator per element.
    for (k, a) in [leg.a_angle__0, leg.a_angle__1, leg.a_angle__2].into_iter().enumerate() {
        assert!(close(a, 0.25 * (0.1 * k as f64 + 2.5)), "angle[{k}] = {a}");
    }
    // Each joint[k] mirrors angle[k] and follows the trunk's Move (a slave in every element), in
    // the same tick, with its own id.
    assert_eq!(robot.leg__joint__2__servo.p_id, 2);
    for k in 0..3 {
        assert!(close(out.goal[k], 0.25 * (0.1 * k as f64 + 2.5) + 0.001 * k as f64), "goal[{k}] = {}", out.goal[k]);
    }
    assert_eq!(out.hot_count, 1);
}

#[test]
fn a_mirror_passed_on_reaches_two_levels_down_in_the_same_tick() {
    let mut robot = pass_through::pass_through::Robot::new();
    let mut out = pass_through::pass_through::Outputs::default();
    // The team (48 ms) decides at ticks 0 and 4; the joint (12 ms) follows the team's actuator
    // through the player's mirror, in the same tick, and holds it in between.
    let commands = [0.5, 0.7, 0.9, 1.1, 1.3, 1.5];
    let mut direct = Vec::new();
    let mut relayed = Vec::new();
    for c in commands {
        robot.step(&pass_through::pass_through::Inputs { command: c }, &mut out, None);
        direct.push(out.direct);
        relayed.push(out.relayed);
    }
    assert_eq!(direct, [0.5, 0.5, 0.5, 0.5, 1.3, 1.3]);
    // The relay gives the same values here (τ = 1, α = 1 from 0: a + (g − a) = g for these).
    assert_eq!(relayed, direct);
}
