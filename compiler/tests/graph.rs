//! `nbhc graph`: DOT snapshots of every valid UI program, SVG well-formedness and content,
//! the instance model of the full robot, program selection.
//!
//! Update the snapshots with `cargo insta test -p nbh-compiler --test graph --review`.

use std::path::{Path, PathBuf};

use nbh_compiler::graph::layout::{Shape, layout};
use nbh_compiler::graph::{Column, Graph, GraphError, LinkKind, dot, svg};
use nbh_compiler::loader::FsLoader;

fn checked(path: &Path) -> nbh_compiler::Checked {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let relative = path.strip_prefix(&root).unwrap_or(path).to_path_buf();
    let c = nbh_compiler::check_files(std::slice::from_ref(&relative), &mut FsLoader).expect("readable test file");
    assert!(!c.has_errors(), "{} must check clean", relative.display());
    c
}

fn full_robot() -> (nbh_compiler::Checked, Graph) {
    let c = checked(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/ui/valid/full_robot.nbh"));
    let g = Graph::select(&c.hir, &c.sources, None).expect("one program");
    (c, g)
}

#[test]
fn dot_snapshots() {
    insta::glob!("ui/valid/*.nbh", |path| {
        let c = checked(path);
        let g = Graph::select(&c.hir, &c.sources, None).expect("one program");
        insta::assert_snapshot!(dot::render(&g));
    });
}

#[test]
fn definitions_snapshot() {
    let c = checked(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/ui/valid/master_slave.nbh"));
    let g = Graph::definitions(&c.hir, &c.sources);
    insta::assert_snapshot!(dot::render(&g));
}

/// Every behavior name of every agent, as it appears in the drawings.
fn behavior_names(c: &nbh_compiler::Checked) -> Vec<String> {
    c.hir.agents.iter().flat_map(|a| a.layers.iter().flat_map(|l| l.behaviors.iter().map(|b| b.name.clone()))).collect()
}

#[test]
fn svg_is_well_formed_and_names_every_behavior() {
    insta::glob!("ui/valid/*.nbh", |path| {
        let c = checked(path);
        let g = Graph::select(&c.hir, &c.sources, None).expect("one program");
        let text = svg::render(&layout(&g));
        if let Err(e) = well_formed(&text) {
            panic!("{}: SVG is not well-formed: {e}", path.display());
        }
        assert!(text.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        for name in behavior_names(&c) {
            assert!(text.contains(&format!(">{name}</text>")), "{}: no behavior `{name}` in the SVG", path.display());
        }
        // Same input, same bytes.
        assert_eq!(text, svg::render(&layout(&Graph::select(&c.hir, &c.sources, None).expect("one program"))));
    });
}

#[test]
fn full_robot_model() {
    let (_, g) = full_robot();
    assert_eq!(g.title, "program KidSize");
    // 1 team + 1 player + 5 body parts + 20 joints, and one template for the joints.
    assert_eq!(g.agents.len(), 28);
    assert_eq!(g.groups.len(), 1);
    let group = &g.groups[0];
    assert_eq!(group.agent, "Joint");
    assert_eq!(group.members.len(), 20);
    assert!(group.members.iter().all(|&m| g.agents[m].group == Some(0)));
    assert_eq!(g.agents[group.template].title, "agent Joint: 20 instances");
    // Ports evaluated per instance: waist is Joint(id = 18).
    let waist = g.agents.iter().find(|a| a.path == "team.player.trunk.waist").expect("waist");
    assert_eq!(waist.args, ["id = 18"]);
    assert_eq!(waist.ports, ["in servo[18]", "out goal[18]", "out compliance[18]"]);
    assert_eq!(waist.mirrors, ["target ← waist", "relax ← relax"], "bound and named mirrors");
    let hip_roll = g.agents.iter().find(|a| a.path == "team.player.right_leg.hip_roll").expect("hip_roll");
    assert_eq!(hip_roll.args, ["id = 7"]);
    // Every joint mirrors `target` (bound per part) and `relax`.
    let into_joints =
        g.links.iter().filter(|l| l.kind == LinkKind::Mirror && group.members.contains(&l.to.agent)).count();
    assert_eq!(into_joints, 40);
    let trunk = g.agents.iter().position(|a| a.path == "team.player.trunk").expect("trunk");
    let waist_i = g.agents.iter().position(|a| a.path == "team.player.trunk.waist").expect("waist");
    let bound = g.links.iter().find(|l| l.to.agent == waist_i && l.to.row == 1).expect("waist.target link");
    assert_eq!((bound.from.agent, bound.from.column), (trunk, Column::Actuator));
    assert_eq!(g.agents[trunk].layers[0].actuators[bound.from.row].name, "waist");
    // Aggregates: waist.hot, neck.hot → trunk.hot; knee.load → load in both legs;
    // trunk.fallen → player.fallen; player.ball_seen → team.ball_seen.
    let aggregates: Vec<(String, String)> = g
        .links
        .iter()
        .filter(|l| l.kind == LinkKind::Aggregate)
        .map(|l| {
            let s = |p: nbh_compiler::graph::Port| {
                let a = &g.agents[p.agent];
                format!("{}.{}", a.path, a.layers[p.layer].sensors[p.row].name)
            };
            (s(l.from), s(l.to))
        })
        .collect();
    for (from, to) in [
        ("team.player.trunk.waist.hot", "team.player.trunk.hot"),
        ("team.player.trunk.neck.hot", "team.player.trunk.hot"),
        ("team.player.left_leg.knee.load", "team.player.left_leg.load"),
        ("team.player.right_leg.knee.load", "team.player.right_leg.load"),
        ("team.player.trunk.fallen", "team.player.fallen"),
        ("team.player.ball_seen", "team.ball_seen"),
    ] {
        assert!(aggregates.contains(&(from.into(), to.into())), "missing aggregate {from} → {to}: {aggregates:?}");
    }
    assert_eq!(aggregates.len(), 6);
    // Slaves: 4 per leg, 3 per arm, all following the trunk.
    assert_eq!(g.masters.len(), 14);
    assert!(g.masters.iter().all(|m| m.master.agent == trunk));
    let walk = &g.agents[trunk].layers[0].behaviors[2];
    assert_eq!((walk.name.as_str(), walk.slaves), ("Walk", 4));
    // Player: every expanded edge, none reduced: chain of 6 (15) + chain of 3 (3, one shared)
    // + 3 single edges + 7 of the two statements that keep the gait's writers apart (W0504).
    let player = g.agents.iter().find(|a| a.path == "team.player").expect("player");
    assert_eq!(player.layers[0].inhibitions.len(), 27);
}

#[test]
fn mirrors_bound_to_a_sibling_are_drawn_from_the_sibling() {
    let c = checked(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/ui/valid/sibling_mirror.nbh"));
    let g = Graph::select(&c.hir, &c.sources, None).expect("one program");
    let name = |p: nbh_compiler::graph::Port| {
        let a = &g.agents[p.agent];
        let l = &a.layers[p.layer];
        let item = match p.column {
            Column::Actuator => &l.actuators[p.row].name,
            _ => &l.sensors[p.row].name,
        };
        format!("{}.{}", a.path, item)
    };
    let mirrors: Vec<(String, String)> =
        g.links.iter().filter(|l| l.kind == LinkKind::Mirror).map(|l| (name(l.from), name(l.to))).collect();
    for (from, to) in [
        ("body.trunk.legs", "body.left_leg.pose"),
        ("body.trunk.legs", "body.right_leg.pose"),
        ("body.trunk.arms", "body.arm.swing"),
        ("body.relax", "body.left_leg.relax"),
        ("body.speed", "body.trunk.speed"),
    ] {
        assert!(mirrors.contains(&(from.into(), to.into())), "missing mirror {from} → {to}: {mirrors:?}");
    }
    assert_eq!(mirrors.len(), 6, "{mirrors:?}");
    let left = g.agents.iter().find(|a| a.path == "body.left_leg").expect("left leg");
    assert_eq!(left.mirrors, ["pose ← trunk.legs", "relax ← relax"]);
    let right = g.agents.iter().find(|a| a.path == "body.right_leg").expect("right leg");
    assert_eq!(right.mirrors, ["pose ← trunk.skills.legs", "relax ← relax"]);
    assert_eq!(left.layers[0].sensors[0].detail, "mirrors trunk.legs");
}

#[test]
fn dot_is_complete() {
    let (_, g) = full_robot();
    let text = dot::render(&g);
    let count = |needle: &str| text.matches(needle).count();
    assert_eq!(count("style=dashed, color="), g.links.iter().filter(|l| l.kind == LinkKind::Mirror).count());
    assert_eq!(count("dir=back"), 6);
    assert_eq!(count("style=dotted"), 14);
    let inhibitions: usize =
        g.agents.iter().filter(|a| a.group.is_none()).flat_map(|a| &a.layers).map(|l| l.inhibitions.len()).sum();
    assert_eq!(count(&format!("color=\"{}\", constraint=false", dot::INHIBIT_COLOR)), inhibitions);
    assert_eq!(count("subgraph cluster_"), 1 + 2 * (7 + 1), "legend, 7 full instances and 1 template of 1 layer each");
    assert!(text.contains("c8 [shape=box"), "joints are chips");
    assert!(text.contains("a1_l0:a0:e -> a2_l0:s1:w [style=dashed"), "player.gait → trunk.gait");
}

#[test]
fn boxes_do_not_overlap() {
    let (_, g) = full_robot();
    let scene = layout(&g);
    // Agent boxes (rx 8) and chips (rx 6).
    let boxes: Vec<(f64, f64, f64, f64)> = scene
        .shapes
        .iter()
        .filter_map(|s| match s {
            Shape::Rect { x, y, w, h, rx, .. } if *rx == 8.0 || *rx == 6.0 => Some((*x, *y, *w, *h)),
            _ => None,
        })
        .collect();
    assert_eq!(boxes.len(), 28);
    for (i, a) in boxes.iter().enumerate() {
        assert!(a.0 >= 0.0 && a.1 >= 0.0 && a.0 + a.2 <= scene.width && a.1 + a.3 <= scene.height);
        for b in &boxes[i + 1..] {
            let apart = a.0 + a.2 <= b.0 || b.0 + b.2 <= a.0 || a.1 + a.3 <= b.1 || b.1 + b.3 <= a.1;
            assert!(apart, "boxes overlap: {a:?} and {b:?}");
        }
    }
}

#[test]
fn selecting_programs() {
    let two = "agent A { layer main period 12 ms { actuator a: real = 0.0; behavior B { activation = 1; a <- 1.0; } } }\n\
               program P { root a: A; }\nprogram Q { period 6 ms; root b: A; }\n";
    let c = nbh_compiler::check_sources(&[("two.nbh", two)]);
    assert!(!c.has_errors());
    assert_eq!(
        Graph::select(&c.hir, &c.sources, None).map(|g| g.title),
        Err(GraphError::SeveralPrograms { known: vec!["P".into(), "Q".into()] })
    );
    assert_eq!(Graph::select(&c.hir, &c.sources, Some("Q")).map(|g| g.title), Ok("program Q".to_string()));
    let unknown = Graph::select(&c.hir, &c.sources, Some("R")).map(|g| g.title);
    assert_eq!(unknown, Err(GraphError::UnknownProgram { name: "R".into(), known: vec!["P".into(), "Q".into()] }));
    let message = unknown.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("no program `R`") && message.contains("P, Q"), "{message}");

    let none = "agent Leaf { layer main period 12 ms { actuator a: real = 0.0; behavior B { activation = 1; a <- 1.0; } } }\n\
                agent Top { part x: Leaf; layer top period 24 ms { sensor s = 1.0; actuator t: real = 0.0; behavior C { activation = s; t <- 1.0; } } }\n";
    let c = nbh_compiler::check_sources(&[("none.nbh", none)]);
    assert!(!c.has_errors(), "{:?}", c.diagnostics);
    let g = Graph::select(&c.hir, &c.sources, None).expect("definitions");
    assert_eq!(g.title, "agent definitions");
    let titles: Vec<(&str, usize)> = g.agents.iter().map(|a| (a.title.as_str(), a.depth)).collect();
    assert_eq!(titles, [("agent Top", 0), ("agent Leaf", 1)], "users above what they use");
    assert_eq!(g.agents[0].parts, ["x: Leaf"]);
    assert!(g.links.is_empty());
    assert!(well_formed(&svg::render(&layout(&g))).is_ok());
}

#[test]
fn the_checker_rejects_broken_xml() {
    assert!(well_formed("<a><b></a>").is_err());
    assert!(well_formed("<a x=1/>").is_err());
    assert!(well_formed("<a>&nope;</a>").is_err());
    assert!(well_formed("<a>x < y</a>").is_err());
    assert!(well_formed("<a></a><b/>").is_err());
    assert!(well_formed("<a t=\"&amp;\"><b/>text &lt;</a>\n").is_ok());
}

/// A small XML well-formedness check: one root element, tags nested and closed, attributes
/// quoted and unique, only the five predefined entities (and numeric ones).
fn well_formed(text: &str) -> Result<(), String> {
    let mut stack: Vec<&str> = Vec::new();
    let mut roots = 0;
    let mut rest = text;
    while !rest.is_empty() {
        match rest.find('<') {
            None => {
                check_text(rest)?;
                if !rest.trim().is_empty() {
                    return Err("text after the root element".into());
                }
                break;
            }
            Some(i) => {
                check_text(&rest[..i])?;
                if stack.is_empty() && !rest[..i].trim().is_empty() {
                    return Err("text outside the root element".into());
                }
                rest = &rest[i..];
            }
        }
        let end = rest.find('>').ok_or("unclosed tag")?;
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            match stack.pop() {
                Some(open) if open == name.trim() => {}
                other => return Err(format!("`</{name}>` closes {other:?}")),
            }
            continue;
        }
        let self_closing = tag.ends_with('/');
        let body = tag.trim_end_matches('/');
        let name_end = body.find(char::is_whitespace).unwrap_or(body.len());
        let name = &body[..name_end];
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == ':') {
            return Err(format!("bad element name `{name}`"));
        }
        let mut seen = Vec::new();
        let mut attrs = body[name_end..].trim();
        while !attrs.is_empty() {
            let eq = attrs.find('=').ok_or(format!("attribute without value in <{name}>"))?;
            let key = attrs[..eq].trim();
            if seen.contains(&key) {
                return Err(format!("duplicate attribute `{key}`"));
            }
            seen.push(key);
            let value = attrs[eq + 1..].trim_start();
            let value = value.strip_prefix('"').ok_or(format!("unquoted attribute `{key}` in <{name}>"))?;
            let close = value.find('"').ok_or("unterminated attribute")?;
            check_text(&value[..close])?;
            attrs = value[close + 1..].trim_start();
        }
        if stack.is_empty() {
            roots += 1;
            if roots > 1 {
                return Err("more than one root element".into());
            }
        }
        if !self_closing {
            stack.push(name);
        }
    }
    if let Some(open) = stack.pop() {
        return Err(format!("`<{open}>` is never closed"));
    }
    if roots == 1 { Ok(()) } else { Err("no root element".into()) }
}

fn check_text(s: &str) -> Result<(), String> {
    if s.contains('>') && s.contains("]]>") {
        return Err("`]]>` in text".into());
    }
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        let end = rest[i..].find(';').ok_or("`&` without `;`")?;
        let entity = &rest[i + 1..i + end];
        let ok = matches!(entity, "amp" | "lt" | "gt" | "quot" | "apos")
            || entity.strip_prefix("#x").is_some_and(|h| u32::from_str_radix(h, 16).is_ok())
            || entity.strip_prefix('#').is_some_and(|d| d.parse::<u32>().is_ok());
        if !ok {
            return Err(format!("unknown entity `&{entity};`"));
        }
        rest = &rest[i + end..];
    }
    if s.chars().any(|c| (c as u32) < 0x20 && c != '\n' && c != '\t' && c != '\r') {
        return Err("control character in text".into());
    }
    Ok(())
}

/// The library draws whatever the check could build, even next to errors: no panic on any UI
/// case, valid or not (the command line refuses programs with errors before drawing).
#[test]
fn never_panics_on_programs_with_errors() {
    insta::glob!("ui/**/*.nbh", |path| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let relative = path.strip_prefix(&root).unwrap_or(path).to_path_buf();
        let Ok(c) = nbh_compiler::check_files(std::slice::from_ref(&relative), &mut FsLoader) else { return };
        let mut graphs = vec![Graph::definitions(&c.hir, &c.sources)];
        graphs.extend((0..c.hir.programs.len()).map(|i| Graph::program(&c.hir, &c.sources, i)));
        for g in graphs {
            assert!(!dot::render(&g).is_empty());
            assert!(well_formed(&svg::render(&layout(&g))).is_ok(), "{}", path.display());
        }
    });
}
