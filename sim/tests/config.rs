//! Configuration: presets, TOML loading, errors that name the field, defaults that match the
//! `nbh_hal` motions.

use nbh_hal::body::{GetupMotion, GoalieMotion, GoalieMotions, KickMotion, Posture, Side};
use nbh_sim::config::{ConfigError, FieldPreset};
use nbh_sim::field::{End, GoalColour};
use nbh_sim::{SimConfig, World};

#[test]
fn the_default_field_is_the_papers_and_hl9x6_the_current_one() {
    let c = SimConfig::kid_size();
    let f = &c.field;
    assert_eq!(f.preset, FieldPreset::Kidsize2007);
    assert_eq!((f.length, f.width, f.border, f.goal_width, f.goal_depth), (6.0, 4.0, 0.7, 1.5, 0.5));
    assert_eq!((f.goal_height, f.goal_wall_height, f.yellow_goal), (0.9, 0.4, End::NegativeX));
    assert!(f.landmark_poles && !f.corner_poles);
    assert_eq!((f.landmark_pole_radius, f.landmark_pole_segment, f.landmark_pole_offset), (0.1, 0.2, 0.4));
    assert_eq!(c.dt, 0.012);
    assert_eq!(SimConfig::default(), c);
    let h = SimConfig::hl9x6();
    let g = &h.field;
    assert_eq!(
        (g.length, g.width, g.goal_width, g.penalty_mark_distance, g.centre_circle_diameter),
        (9.0, 6.0, 2.6, 1.5, 1.5)
    );
    assert!(g.corner_poles && !g.landmark_poles && g.goal_wall_height == 0.0);
    assert_eq!((&h.ball, &h.camera, &h.game), (&c.ball, &c.camera, &c.game), "only the field differs");
    h.validate().unwrap();
    c.validate().unwrap();
}

#[test]
fn the_paper_field_has_two_landmark_poles_in_the_goals_colours() {
    let world = World::new(&SimConfig::kid_size(), 1, 1, 1).unwrap();
    let field = world.field();
    assert_eq!(field.goal_colour(End::NegativeX), GoalColour::Yellow);
    assert_eq!(field.goal_colour(End::PositiveX), GoalColour::Blue);
    // Field order: −y, then +y; seen from the field, the +y pole has the −x (yellow) goal on its left.
    let poles: Vec<_> = field.landmarks.iter().map(|l| (l.pole.pos.x, l.pole.pos.y, l.outer)).collect();
    assert_eq!(poles, [(0.0, -2.4, GoalColour::Blue), (0.0, 2.4, GoalColour::Yellow)]);
    assert!(field.corner_poles().is_empty() && field.obstacle_poles().is_empty());
    assert_eq!(field.poles.len(), 2, "the landmark poles are physical: the ball bounces off them");
    // A blue goal at −x swaps the poles' colour orders.
    let swapped = SimConfig::from_toml("[field]\nyellow_goal = \"positive_x\"\n").unwrap();
    let world = World::new(&swapped, 1, 1, 1).unwrap();
    assert_eq!(world.field().goal_colour(End::NegativeX), GoalColour::Blue);
    assert_eq!(world.field().landmarks[1].outer, GoalColour::Blue);
}

#[test]
fn a_preset_gives_the_field_keys_a_file_leaves_out() {
    let h = SimConfig::from_toml("[field]\npreset = \"hl9x6\"\n").unwrap();
    assert_eq!(h, SimConfig::hl9x6());
    let mixed =
        SimConfig::from_toml("[field]\npreset = \"hl9x6\"\ngoal_width = 2.0\n[ball]\nfriction = 1.0\n").unwrap();
    assert_eq!((mixed.field.length, mixed.field.goal_width, mixed.ball.friction), (9.0, 2.0, 1.0));
    assert!(mixed.field.corner_poles);
    let paper = SimConfig::from_toml("[field]\npreset = \"kidsize2007\"\nlength = 7.0\n").unwrap();
    assert_eq!((paper.field.length, paper.field.width), (7.0, 4.0));
    let e = SimConfig::from_toml("[field]\npreset = \"spl\"\n").unwrap_err().to_string();
    assert!(e.contains("preset") && e.contains("kidsize2007") && e.contains("hl9x6"), "{e}");
    let e = SimConfig::from_toml("[field]\nyellow_goal = \"left\"\n").unwrap_err().to_string();
    assert!(e.contains("yellow_goal") && e.contains("negative_x"), "{e}");
    assert_eq!(FieldPreset::parse("hl9x6"), Ok(FieldPreset::Hl9x6));
    assert!(FieldPreset::parse("x").unwrap_err().contains("kidsize2007"));
    // The keys left out come from the file's preset: its 2.6 m goal does not fit a 2.5 m wide
    // field, the default's 1.5 m goal does.
    let e = SimConfig::from_toml("[field]\npreset = \"hl9x6\"\nwidth = 2.5\n").unwrap_err().to_string();
    assert!(e.contains("field.goal_width"), "{e}");
    assert_eq!(SimConfig::from_toml("[field]\nwidth = 2.5\n").unwrap().field.goal_width, 1.5);
}

#[test]
fn motion_durations_match_the_hal_motions() {
    let c = SimConfig::kid_size();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    assert!(close(c.kick.duration, KickMotion::new(c.dt).sequence(Side::Left, 1.0, 0.0).duration()));
    let getup = GetupMotion::new(c.dt).sequence(Posture::Prone).map(|s| s.duration());
    assert!(close(c.contact.getup_time, getup.unwrap_or(0.0)));
    let goalie = GoalieMotions::new(c.dt);
    let dive = goalie.sequence(GoalieMotion::DiveLeft).map(|s| s.duration()).unwrap_or(0.0);
    let bend = goalie.sequence(GoalieMotion::BendForward).map(|s| s.duration()).unwrap_or(0.0);
    assert!(close(c.dive.duration, dive) && close(c.dive.bend_duration, bend));
    // The foot meets the ball at the end of the kick's fourth keyframe (the swing).
    let frames = KickMotion::new(c.dt).sequence(Side::Left, 1.0, 0.0);
    let swing_end: f64 = frames.frames()[..4].iter().map(|k| k.duration).sum();
    assert!(close(c.kick.contact_time, swing_end), "{swing_end}");
}

#[test]
fn toml_round_trips_and_missing_keys_take_defaults() {
    for c in [SimConfig::kid_size(), SimConfig::hl9x6()] {
        assert_eq!(SimConfig::from_toml(&c.to_toml()), Ok(c));
    }
    let partial = SimConfig::from_toml("[ball]\nfriction = 1.5\n[field]\nobstacles = [[1.0, 0.5]]\n").unwrap();
    assert_eq!(partial.ball.friction, 1.5);
    assert_eq!(partial.field.obstacles, vec![[1.0, 0.5]]);
    assert_eq!(partial.ball.radius, SimConfig::kid_size().ball.radius);
    assert_eq!(SimConfig::from_toml(""), Ok(SimConfig::kid_size()));
}

#[test]
fn errors_name_the_field() {
    let e = SimConfig::from_toml("[ball]\nfriction = -1.0\n").unwrap_err();
    assert!(matches!(e, ConfigError::OutOfRange { field: "ball.friction", .. }), "{e:?}");
    assert!(e.to_string().contains("ball.friction"), "{e}");
    let e = SimConfig::from_toml("[ball]\nfrictoin = 1.0\n").unwrap_err().to_string();
    assert!(e.contains("frictoin"), "{e}");
    let e = SimConfig::from_toml("[camera]\nball_range = \"far\"\n").unwrap_err().to_string();
    assert!(e.contains("ball_range"), "{e}");
    let e = SimConfig::from_toml("[field]\ngoal_width = 7.0\n").unwrap_err().to_string();
    assert!(e.contains("field.goal_width") && e.contains("field.width"), "{e}");
    let e = SimConfig::from_toml("[network]\ncapacity = 0\n").unwrap_err().to_string();
    assert!(e.contains("network.capacity"), "{e}");
    let e = SimConfig::from_toml("dt = nan\n").unwrap_err().to_string();
    assert!(e.contains("`dt`"), "{e}");
    let e = SimConfig::load(std::path::Path::new("/nonexistent/sim.toml")).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/sim.toml"), "{e}");
}

#[test]
fn world_rejects_bad_configs_and_team_sizes() {
    let mut c = SimConfig::kid_size();
    assert!(World::new(&c, 0, 12, 0).unwrap_err().to_string().contains("12 robots"));
    c.ball.radius = 0.0;
    assert!(World::new(&c, 0, 1, 1).unwrap_err().to_string().contains("ball.radius"));
}

// ---------------------------------------------------------------------------------------------
// The examples: each used to pass validation and then panic, overflow or run for days.

/// The error message for a one-line TOML file (which must be rejected).
fn rejected(toml: &str) -> String {
    match SimConfig::from_toml(toml) {
        Ok(_) => panic!("accepted: {toml}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_replace_inset_beyond_half_the_field_is_refused_before_clamp_panics() {
    let e = rejected("[ball]\nreplace_inset = 5.0\n");
    assert!(e.contains("`ball.replace_inset` = 5 must be below half the field width (2 m)"), "{e}");
    assert!(e.contains("`field.width`"), "names the other key: {e}");
    // On the 9 m × 6 m field the limit is 3 m.
    let mut c = SimConfig::hl9x6();
    c.ball.replace_inset = 2.9;
    c.validate().unwrap();
    c.ball.replace_inset = 3.0;
    assert!(World::new(&c, 0, 1, 1).unwrap_err().to_string().contains("below half the field width (3 m)"));
    // A narrow, short field: the length limits it.
    let e = rejected(
        "[field]\nlength = 2.0\nwidth = 2.0\ncentre_circle_diameter = 0.5\npenalty_mark_distance = 0.5\ngoal_width = 1.0\n[ball]\nreplace_inset = 1.0\n",
    );
    assert!(e.contains("`ball.replace_inset` = 1 must be below half the field width (1 m)"), "{e}");
}

#[test]
fn a_tiny_step_and_a_huge_half_are_refused() {
    let e = rejected("dt = 0.00001\n");
    assert!(e.contains("`dt` = 1e-5 is outside its range [0.001, 0.05] s"), "{e}");
    let e = rejected("[game]\nhalf_duration = 1e9\n");
    assert!(e.contains("`game.half_duration` = 1e9 is outside its range [1, 3600] s"), "{e}");
    let e = rejected("[game]\nhalf_time_break = 1e12\n");
    assert!(e.contains("`game.half_time_break`"), "{e}");
}

#[test]
fn a_kick_off_time_that_overflows_the_tick_sum_is_refused() {
    let e = rejected("[game]\nkick_off_time = 1e300\n");
    assert!(e.contains("`game.kick_off_time` = 1e300 is outside its range [0, 60] s"), "{e}");
    // The longest kick-off time at the shortest step stays far from any overflow.
    let mut c = SimConfig::kid_size();
    (c.dt, c.game.kick_off_time) = (0.001, 60.0);
    let mut w = World::new(&c, 0, 1, 1).unwrap();
    w.set_game_state(nbh_sim::GameState::Set);
    w.set_game_state(nbh_sim::GameState::Playing);
    w.step(&[]);
}

#[test]
fn huge_radii_and_noise_are_refused() {
    for (toml, key) in [
        ("[robot]\nradius = 1e300\n", "robot.radius"),
        ("[ball]\nradius = 1e9\n", "ball.radius"),
        ("[field]\npost_radius = 1e308\n", "field.post_radius"),
        ("[field]\npole_radius = 5.0\n", "field.pole_radius"),
        ("[robot]\nodometry_noise = 1e200\n", "robot.odometry_noise"),
        ("[camera]\nnoise_base = inf\n", "camera.noise_base"),
        ("[kick]\nspeed_noise = 1e300\n", "kick.speed_noise"),
    ] {
        let e = rejected(toml);
        assert!(e.contains(&format!("`{key}` = ")) && e.contains("is outside its range ["), "{toml}: {e}");
    }
    // Radii in range can still not fit together: a 0.3 m robot holds the ball beyond its kick's reach.
    let e = rejected("[robot]\nradius = 0.3\n");
    assert!(e.contains("`kick.reach` = 0.32 must be more than `robot.radius` + `ball.radius` (0.375 m)"), "{e}");
}

#[test]
fn errors_give_key_value_range_and_what_to_do() {
    let e = SimConfig::from_toml("[camera]\nyaws = [0.0, 9.0, 0.0]\n").unwrap_err();
    assert_eq!(
        e,
        ConfigError::OutOfRange { field: "camera.yaws", value: "9 (entry 1)".into(), range: "[-6.3, 6.3] rad".into() }
    );
    assert!(e.to_string().ends_with("set it within the range (the parameter table of docs/sim.md)"), "{e}");
    let e = SimConfig::from_toml("[network]\nmax_message = 100000\n").unwrap_err();
    assert_eq!(e.field(), Some("network.max_message"));
    assert!(e.to_string().contains("= 100000 is outside its range [1, 65507] bytes"), "{e}");
    let e = SimConfig::from_toml("[network]\nloss = nan\n").unwrap_err().to_string();
    assert!(e.contains("`network.loss` = NaN is outside its range [0, 1];"), "{e}");
    let many: Vec<String> = (0..17).map(|i| format!("[{}.0, 0.0]", i % 4)).collect();
    let e = rejected(&format!("[field]\nobstacles = [{}]\n", many.join(", ")));
    assert!(e.contains("`field.obstacles` = a list of 17 poles is outside its range [0, 16] poles"), "{e}");
    let e = rejected("[field]\nobstacles = [[1.0, 0.5], [5.0, 0.0]]\n");
    assert!(e.contains("`field.obstacles` = [5, 0] (entry 1) must be inside the field lines (|x| ≤ 3 m"), "{e}");
    let e = rejected("[kick]\nreach = 0.15\n");
    assert!(e.contains("change `kick.reach` or `robot.radius` or `ball.radius`"), "{e}");
}

/// Every range is closed: its ends pass the range check (they may still conflict with other
/// keys at their defaults), and a value just outside is refused naming the key. This also
/// checks that each key of the table is the TOML key of the value it reads.
#[test]
fn every_bound_is_closed_and_named_by_its_toml_key() {
    use nbh_sim::config::BOUNDS;
    let defaults = SimConfig::kid_size();
    for b in BOUNDS {
        let toml_with = |v: f64| {
            let len = b.values(&defaults).count();
            let one = if b.integer { format!("{}", v as i64) } else { format!("{v:?}") };
            let value = if len == 1 { one } else { format!("[{}]", vec![one; len].join(", ")) };
            match b.key.split_once('.') {
                Some((section, name)) => format!("[{section}]\n{name} = {value}\n"),
                None => format!("{} = {value}\n", b.key),
            }
        };
        for end in [b.min, b.max] {
            match SimConfig::from_toml(&toml_with(end)) {
                Ok(c) => assert!(b.values(&c).all(|v| v == end), "{}", b.key),
                Err(e) => assert!(matches!(e, ConfigError::Conflict { .. }), "{} = {end}: {e}", b.key),
            }
        }
        let outside = if b.integer { [b.min - 1.0, b.max + 1.0] } else { [b.min - 1e-3, b.max * 1.01 + 1e-3] };
        for v in outside {
            let e = SimConfig::from_toml(&toml_with(v)).unwrap_err();
            if b.integer && (v < 0.0 || v > 255.0 && b.key == "game.team_numbers") {
                // Out of the integer type: the parser names the key.
                assert!(e.to_string().contains(b.key.rsplit('.').next().unwrap()), "{e}");
                continue;
            }
            assert_eq!(e.field(), Some(b.key), "{} = {v}: {e}", b.key);
            assert!(e.to_string().contains(&b.range()), "{e}");
        }
    }
}

/// One broken config per constraint (each from the defaults), so every rule can be reached and
/// names its first key.
#[test]
fn every_constraint_is_checked_and_names_its_keys() {
    use nbh_sim::config::RELATIONS;
    let cases: &[(&str, &str)] = &[
        ("[ball]\nreplace_inset = 3.0\n", "`ball.replace_inset` < `field.width` / 2"),
        (
            "[field]\nlength = 4.0\nwidth = 12.0\ncentre_circle_diameter = 0.5\npenalty_mark_distance = 1.0\n[ball]\nreplace_inset = 2.5\n",
            "`ball.replace_inset` < `field.length` / 2",
        ),
        ("[field]\ngoal_width = 5.95\n", "`field.goal_width` + 2 · `field.post_radius` < `field.width`"),
        ("[field]\ngoal_width = 0.3\n[ball]\nradius = 0.2\n", "`field.goal_width` > 2 · `ball.radius`"),
        ("[field]\npenalty_mark_distance = 4.5\n", "`field.penalty_mark_distance` < `field.length` / 2"),
        ("[field]\nlength = 30.0\ncentre_circle_diameter = 6.0\n", "`field.centre_circle_diameter` < `field.width`"),
        (
            "[field]\ncentre_circle_diameter = 3.0\n",
            "`field.centre_circle_diameter` / 2 + `robot.radius` ≤ `field.length` / 4",
        ),
        (
            "[field]\nobstacles = [[0.0, 3.5]]\n",
            "every `field.obstacles` entry [x, y] lies within ±`field.length` / 2 in x and ±`field.width` / 2 in y",
        ),
        ("[field]\ngoal_wall_height = 1.0\n", "`field.goal_wall_height` ≤ `field.goal_height`"),
        (
            "[field]\nlandmark_pole_offset = 0.65\n",
            "with `field.landmark_poles`, `field.landmark_pole_offset` + `field.landmark_pole_radius` ≤ `field.border`",
        ),
        ("[game]\nleave_margin = 1.0\n", "`game.leave_margin` < `field.border`"),
        (
            "[ball]\nstop_speed = 0.5\nmax_speed = 0.5\n[kick]\nmin_speed = 0.1\nmax_speed = 0.5\n",
            "`ball.stop_speed` < `ball.max_speed`",
        ),
        ("[kick]\nmin_speed = 4.0\n", "`kick.min_speed` ≤ `kick.max_speed`"),
        ("[kick]\nmax_speed = 7.0\n", "`kick.max_speed` ≤ `ball.max_speed`"),
        ("[kick]\ncontact_time = 2.8\n", "`kick.contact_time` < `kick.duration`"),
        ("[kick]\nreach = 0.195\n", "`kick.reach` > `robot.radius` + `ball.radius`"),
        ("[dive]\ncover_delay = 1.15\n", "`dive.cover_delay` < `dive.duration`"),
        ("[dive]\nduration = 3.0\ncover_delay = 2.5\n", "`dive.cover_delay` < `dive.bend_duration`"),
        ("[camera]\nball_range_walking = 5.0\n", "`camera.ball_range_walking` ≤ `camera.ball_range`"),
        (
            "[camera]\nheight = 3.0\ntilt = 0.0\nvertical_fov = 0.5\n",
            "`camera.height` / tan(min(`camera.tilt` + `camera.vertical_fov` / 2, 1.5)) < each of `camera.ball_range_walking`, `camera.landmark_range`, `camera.obstacle_range`",
        ),
        ("[game]\nteam_numbers = [7, 7]\n", "the two `game.team_numbers` differ"),
    ];
    assert_eq!(cases.len(), RELATIONS.len(), "one case per constraint");
    for (relation, (toml, rule)) in RELATIONS.iter().zip(cases) {
        assert_eq!(relation.rule, *rule);
        let e = SimConfig::from_toml(toml).unwrap_err();
        let ConfigError::Conflict { field, keys, .. } = &e else { panic!("{toml}: {e}") };
        assert_eq!((*field, *keys), (relation.keys[0], relation.keys), "{toml}: {e}");
        let text = e.to_string();
        assert!(relation.keys.iter().all(|k| text.contains(&format!("`{k}`"))), "{text}");
    }
}

// ---------------------------------------------------------------------------------------------
// docs/sim.md repeats the tables of the code; these tests keep the two equal.

fn docs() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/sim.md")).unwrap()
}

/// The cells of the rows of the markdown table whose header starts with `header`.
fn table(text: &str, header: &str) -> Vec<Vec<String>> {
    let start = text.find(header).unwrap_or_else(|| panic!("no table `{header}` in docs/sim.md"));
    text[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split(" | ").map(|c| c.trim().to_string()).collect())
        .collect()
}

fn numbers(cell: &str) -> Vec<f64> {
    cell.trim_matches(|c| c == '[' || c == ']')
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap_or_else(|_| panic!("not a number: `{s}` in `{cell}`")))
        .collect()
}

#[test]
fn docs_list_the_same_ranges_units_and_defaults_as_the_code() {
    use nbh_sim::config::{BOUNDS, MAX_OBSTACLES};
    let rows = table(&docs(), "| key | default | min | max | unit | meaning |");
    let defaults = SimConfig::kid_size();
    let mut seen = Vec::new();
    for row in &rows {
        let key = row[0].trim_matches('`');
        seen.push(key.to_string());
        let (default, min, max, unit) = (&row[1], &row[2], &row[3], &row[4]);
        let not_a_number = |text: &str| assert_eq!((default.as_str(), min.as_str(), max.as_str()), (text, "–", "–"));
        match key {
            "field.preset" => not_a_number("\"kidsize2007\""),
            "field.yellow_goal" => not_a_number("\"negative_x\""),
            "field.corner_poles" => not_a_number("false"),
            "field.landmark_poles" => not_a_number("true"),
            "field.obstacles" => {
                assert!(defaults.field.obstacles.is_empty() && default == "[]");
                assert_eq!(
                    (numbers(min), numbers(max), unit.as_str()),
                    (vec![0.0], vec![MAX_OBSTACLES as f64], "poles")
                );
            }
            _ => {
                let b = BOUNDS.iter().find(|b| b.key == key).unwrap_or_else(|| panic!("`{key}` is not in BOUNDS"));
                assert_eq!((numbers(min), numbers(max)), (vec![b.min], vec![b.max]), "range of `{key}`");
                assert_eq!(unit, b.unit, "unit of `{key}`");
                let code: Vec<f64> = b.values(&defaults).collect();
                let doc = numbers(default);
                assert_eq!(doc.len(), code.len(), "default of `{key}`");
                for (d, c) in doc.iter().zip(&code) {
                    // The docs round to at most 4 digits (2.443 for 140°).
                    assert!((d - c).abs() <= 5e-4 * c.abs().max(1.0), "default of `{key}`: docs {d}, code {c}");
                }
            }
        }
    }
    let mut expected: Vec<String> = BOUNDS.iter().map(|b| b.key.to_string()).collect();
    expected.extend(
        ["field.preset", "field.yellow_goal", "field.corner_poles", "field.landmark_poles", "field.obstacles"]
            .map(String::from),
    );
    let (mut a, mut b) = (seen.clone(), expected);
    a.sort();
    b.sort();
    assert_eq!(a, b, "docs/sim.md lists every key once");
}

#[test]
fn docs_list_every_constraint_as_the_code_states_it() {
    use nbh_sim::config::RELATIONS;
    let rows = table(&docs(), "| constraint | why |");
    let listed: Vec<(&str, &str)> = rows.iter().map(|r| (r[0].as_str(), r[1].as_str())).collect();
    let code: Vec<(&str, &str)> = RELATIONS.iter().map(|r| (r.rule, r.why)).collect();
    assert_eq!(listed, code);
}
