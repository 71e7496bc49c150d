//! Robot model loading: the shipped models are complete, and every kind of bad config gives an
//! error that names the field (and the line, for TOML errors).

use nbh_hal::body::{Joint, ModelError, RobotKind, RobotModel};

fn kid_text() -> String {
    RobotKind::KidSize.source_text().to_string()
}

fn load(text: &str) -> Result<RobotModel, ModelError> {
    RobotModel::from_toml_str(text, "test.toml")
}

fn expect_error(text: &str, field: &str) -> ModelError {
    match load(text) {
        Ok(_) => panic!("config accepted, expected an error about {field}"),
        Err(e) => {
            assert_eq!(e.field, field, "error: {e}");
            let shown = e.to_string();
            assert!(shown.contains(field) && shown.contains("test.toml"), "{shown}");
            e
        }
    }
}

#[test]
fn shipped_files_match_the_paper() {
    let kid = load(&kid_text()).expect("kidsize.toml loads");
    assert_eq!(kid.name, "KidSize");
    assert!((kid.height - 0.60).abs() < 1e-12);
    assert_eq!(kid.drives.len(), 20);
    let teen = RobotModel::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/config/teensize.toml")))
        .expect("teensize.toml loads");
    assert_eq!(teen.drives.len(), 21);
    assert_eq!(teen.servo_count(), 33);
    // Pairs everywhere in legs and trunk except the yaw axes.
    for d in &teen.drives {
        let is_arm = (12..18).contains(&d.joint.index());
        let is_yaw = matches!(d.joint, Joint::LeftHipYaw | Joint::RightHipYaw | Joint::TrunkYaw);
        assert_eq!(d.slave.is_some(), !is_arm && !is_yaw, "{:?}", d.joint);
    }
    assert_eq!(&teen, RobotKind::TeenSize.model());
}

#[test]
fn missing_field_is_named_with_its_line() {
    let text = kid_text().replace("thigh = 0.13\n", "");
    let e = expect_error(&text, "segments.thigh");
    assert!(e.message.contains("thigh"), "{e}");
    assert!(e.location.is_some());
}

#[test]
fn wrong_type_is_named() {
    let text = kid_text().replace("shank = 0.13", "shank = \"long\"");
    let e = expect_error(&text, "segments.shank");
    let (line, _) = e.location.expect("line known");
    assert_eq!(text.lines().nth(line - 1).map(str::trim), Some("shank = \"long\""));
}

#[test]
fn unknown_field_is_named() {
    let text = kid_text().replace("max_vx = 0.30", "max_vx = 0.30\nmax_speed = 3.0");
    let e = expect_error(&text, "gait.max_speed");
    assert!(e.message.contains("unknown field"), "{e}");
}

#[test]
fn semantic_errors_name_the_field() {
    let base = kid_text();
    expect_error(&base.replace("thigh = 0.13", "thigh = -0.13"), "segments.thigh");
    expect_error(&base.replace("swing_duty = 0.35", "swing_duty = 0.6"), "gait.swing_duty");
    expect_error(&base.replace("voltage_critical = 16.5", "voltage_critical = 18.0"), "health.voltage_critical");
    expect_error(
        &base.replace("[joints.left_knee]\nmin = 0.0\nmax = 2.4", "[joints.left_knee]\nmin = 2.4\nmax = 0.0"),
        "joints.left_knee.max",
    );
    expect_error(&base.replace("{ id = 4, sign = 1 }", "{ id = 3, sign = 1 }"), "joints.left_knee.servos[0].id");
    expect_error(&base.replace("{ id = 4, sign = 1 }", "{ id = 400, sign = 1 }"), "joints.left_knee.servos[0].id");
    expect_error(&base.replace("{ id = 4, sign = 1 }", "{ id = 4, sign = 2 }"), "joints.left_knee.servos[0].sign");
    expect_error(
        &base.replace("{ id = 4, sign = 1 }", "{ id = 4, sign = 1, offset = 1.0 }"),
        "joints.left_knee.servos[0].offset",
    );
    expect_error(&base.replace("[joints.left_knee]", "[joints.left_toe]"), "joints.left_toe");
    expect_error(&base.replace("servos = [{ id = 4, sign = 1 }]", "servos = []"), "joints.left_knee.servos");
}

#[test]
fn missing_joint_is_named() {
    let text = kid_text();
    let start = text.find("[joints.right_elbow]").expect("present");
    let end = text[start..].find("\n\n").map_or(text.len(), |i| start + i);
    let cut = format!("{}{}", &text[..start], &text[end..]);
    expect_error(&cut, "joints.right_elbow");
}

#[test]
fn unreadable_file_says_so() {
    let e = RobotModel::load(std::path::Path::new("/nonexistent/robot.toml")).expect_err("no such file");
    assert!(e.to_string().contains("/nonexistent/robot.toml") && e.message.contains("cannot read"), "{e}");
}

#[test]
fn syntax_error_has_a_location() {
    let e = load("name = \"x\"\nheight = \n").expect_err("bad toml");
    assert!(e.location.is_some_and(|(line, _)| line == 2), "{e}");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 500,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6e62_6822),
        failure_persistence: None,
        ..proptest::prelude::ProptestConfig::default()
    })]

    /// Arbitrary text, and the shipped file with a stretch replaced by arbitrary text, never
    /// panic: they load or give an error naming a field.
    #[test]
    fn garbage_never_panics(junk in "\\PC{0,80}", at in 0usize..3000, len in 0usize..40) {
        let _ = load(&junk);
        let text = kid_text();
        let mut start = at.min(text.len());
        while !text.is_char_boundary(start) { start -= 1; }
        let mut end = (start + len).min(text.len());
        while !text.is_char_boundary(end) { end -= 1; }
        let mangled = format!("{}{}{}", &text[..start], junk, &text[end..]);
        if let Err(e) = load(&mangled) {
            proptest::prop_assert!(!e.field.is_empty());
            proptest::prop_assert!(!e.to_string().is_empty());
        }
    }
}

#[test]
fn shipped_limits_are_mirror_symmetric() {
    for robot in [RobotKind::KidSize, RobotKind::TeenSize] {
        let g = robot.model().geometry;
        for joint in Joint::ALL.into_iter().filter(|j| j.side() == Some(nbh_hal::body::Side::Left)) {
            let (l, r) = (g.limit(joint), g.limit(joint.mirrored()));
            let expected = if joint.mirror_negates() { (-l.max, -l.min) } else { (l.min, l.max) };
            assert_eq!((r.min, r.max), expected, "{robot:?} {joint:?}");
        }
    }
}
