//! The lowered plan of `test` blocks (`nbh_compiler::testplan`): ticks, writes, expectations and
//! operands as the check computes them, and the promise that tests change no generated code.

use nbh_compiler::check::consts::Value;
use nbh_compiler::diagnostics::{Color, render_human};
use nbh_compiler::testplan::{Source, TestPlan};

const PROGRAM: &str = r#"
struct Percept { pos: vec2, conf: real }
hardware { in ball: Percept; in servo[2]: real; out walk: vec3; }
agent Joint(id: int) {
    layer servo period 12 ms {
        input angle = servo[id];
        actuator hot: bool = false;
        behavior Watch { activation = 1; hot <- angle > 1.0; }
    }
}
agent Player {
    part left: Joint(id = 0);
    part right: Joint(id = 1);
    layer soccer period 24 ms {
        input ball = ball;
        sensor seen = ball.conf > 0.5;
        actuator walk: vec3 = [0.0, 0.0, 0.0] -> walk;
        behavior Search { activation = if seen { 0 } else { 1 }; walk <- [0.0, 0.0, 0.5]; }
    }
}
program Striker { period 12 ms; root player: Player; }
"#;

fn plans(tests: &str) -> Vec<TestPlan> {
    let checked = nbh_compiler::check_sources(&[("program.nbh", PROGRAM), ("tests.nbh", tests)]);
    let rendered = render_human(&checked.sources, &checked.diagnostics, Color::Never);
    assert!(checked.diagnostics.is_empty(), "{rendered}");
    checked.hir.tests
}

#[test]
fn times_become_base_ticks_counted_exactly() {
    let plans = plans(
        r#"test "t" {
            at 0 s: ball.conf = 1.0;
            after 1 s: expect seen;
            after 1 s: expect seen;
            during 2.5 s .. 3 s: expect seen;
            after 12 ms: expect seen;
        }"#,
    );
    let [plan] = plans.as_slice() else { panic!("one plan: {plans:?}") };
    assert_eq!(plan.name, "t");
    assert_eq!(plan.program, "Striker");
    assert_eq!(plan.base_period_us, 12_000);
    let ranges: Vec<(u64, u64)> = plan.expectations.iter().map(|e| (e.first_tick, e.last_tick)).collect();
    // 1 s is tick 84 (1.008 s); 2 s is tick 167, not 2 × 84; 2.5 s .. 3 s holds ticks 209 ..= 250;
    // 12 ms after the range's end (3 s) is tick 251.
    assert_eq!(ranges, [(84, 84), (167, 167), (209, 250), (251, 251)]);
    assert_eq!(plan.ticks, 252);
}

#[test]
fn writes_are_ports_elements_and_fields_with_constant_values() {
    let plans = plans(
        r#"const HOT: real = 1.5;
        test "w" {
            at 0 s: ball = Percept { pos: [1.0, 2.0], conf: 0.5 }, servo[1] = HOT;
            at 0.1 s: ball.pos.y = -2.0;
            after 0 s: expect right.hot;
        }"#,
    );
    let plan = &plans[0];
    let written: Vec<(u64, Option<u32>, Vec<u32>, Value)> =
        plan.writes.iter().map(|w| (w.tick, w.index, w.fields.clone(), w.value.clone())).collect();
    assert_eq!(
        written,
        [
            (0, None, vec![], Value::Struct(vec![Value::Vec2([1.0, 2.0]), Value::Real(0.5)])),
            (0, Some(1), vec![], Value::Real(1.5)),
            // `pos` is field 0 of `Percept`, `y` component 1 of a `vec2`.
            (9, None, vec![0, 1], Value::Real(-2.0)),
        ]
    );
    assert_eq!(plan.ticks, 10);
}

#[test]
fn operands_are_resolved_in_the_instance_tree_and_shared() {
    let plans = plans(
        r#"test "o" {
            at 0 s: expect active(Search) == 1.0 && walk.z == 0.5 && player.walk.z == walk.z;
            at 0 s: expect left.hot == left.servo.hot, expect active(player.soccer.Search) > 0.0;
        }"#,
    );
    let plan = &plans[0];
    let sources: Vec<(&str, &Source)> = plan.operands.iter().map(|o| (o.text.as_str(), &o.source)).collect();
    let texts: Vec<&str> = sources.iter().map(|(t, _)| *t).collect();
    // `walk` is the port; `player.walk` the actuator; `left.servo.hot` is `left.hot` again;
    // `active(player.soccer.Search)` is `active(Search)` again.
    assert_eq!(texts, ["active(Search)", "walk", "player.walk", "left.hot"]);
    assert!(matches!(sources[0].1, Source::Activation { instance, layer: 0, .. } if instance == "player"));
    assert!(matches!(sources[1].1, Source::Output { .. }));
    assert!(matches!(sources[2].1, Source::Actuator { instance, layer: 0, .. } if instance == "player"));
    assert!(matches!(sources[3].1, Source::Actuator { instance, layer: 0, .. } if instance == "player.left"));
    assert_eq!(plan.expectations[0].reads, [0, 1, 2]);
    assert_eq!(plan.expectations[1].reads, [3]);
    assert_eq!(plan.expectations[2].reads, [0]);
}

#[test]
fn tests_change_no_generated_code() {
    let roots = |files: &[(&str, &str)]| {
        let mut memory = nbh_compiler::loader::MemoryLoader::new(files.iter().map(|(n, t)| (*n, *t)));
        let paths: Vec<std::path::PathBuf> = files.iter().map(|(n, _)| n.into()).collect();
        let (checked, code) = nbh_compiler::build_files(&paths, &mut memory).unwrap();
        assert!(checked.diagnostics.is_empty());
        code.unwrap()
    };
    let alone = roots(&[("program.nbh", PROGRAM)]);
    let tests = r#"use "program.nbh"; test "t" { at 0 s: ball.conf = 1.0; after 1 s: expect seen; }"#;
    let with_tests = roots(&[("program.nbh", PROGRAM), ("tests.nbh", tests)]);
    assert_eq!(alone, with_tests, "a file of tests is not named in the header, and adds no code");
    let inline = format!("{PROGRAM}\ntest \"t\" {{ at 0 s: ball.conf = 1.0; after 1 s: expect seen; }}\n");
    let inline_code = roots(&[("program.nbh", &inline)]);
    assert_eq!(alone, inline_code, "a test next to the program adds no code");
}
