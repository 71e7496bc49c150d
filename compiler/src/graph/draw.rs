//! Drawing placed boxes as [`Shape`]s: agent boxes, layer columns with their badges, the
//! inhibition ladder, chips and the legend.
//!
//! Guarantees: every text is drawn inside the box whose width [`super::layout`] computed for
//! it with the same metrics, so labels fit; the ladder draws every inhibition edge of a layer,
//! a dot at the inhibitor's row and an arrowhead at each inhibited row on the inhibitor's own
//! vertical line, so no two edges share a mark.

use super::layout::*;
use super::svg::{DERIVED_COLOR, actuator_badge, sensor_badge};
use super::{AgentBox, LayerBox, dot};

pub(super) fn parts_line(a: &AgentBox) -> String {
    format!("parts: {}", a.parts.join(", "))
}

pub(super) fn draw_chip(scene: &mut Scene, a: &AgentBox, x: f64, y: f64, s: &BoxSize) {
    scene.shapes.push(Shape::Rect { x, y, w: s.w, h: s.h, rx: 6.0, fill: "#f3f7fb", stroke: "#546e7a", dashed: false });
    for (k, line) in chip_lines(a).iter().enumerate() {
        let (bold, color) = if k == 0 { (true, "#111111") } else { (false, "#444444") };
        scene.shapes.push(Shape::Text {
            x: x + PAD,
            y: y + 18.0 + k as f64 * 13.0,
            size: SMALL,
            text: line.clone(),
            color,
            bold,
            italic: false,
            middle: false,
        });
    }
}

pub(super) fn draw_box(scene: &mut Scene, a: &AgentBox, x: f64, y: f64, s: &BoxSize, template: bool) {
    let fill = if template { "#f6f6ee" } else { "#fafafa" };
    scene.shapes.push(Shape::Rect { x, y, w: s.w, h: s.h, rx: 8.0, fill, stroke: "#455a64", dashed: template });
    scene.shapes.push(Shape::Text {
        x: x + PAD,
        y: y + 17.0,
        size: FONT + 1.0,
        text: a.title.clone(),
        color: "#111111",
        bold: true,
        italic: false,
        middle: false,
    });
    if !a.args.is_empty() {
        let ax = x + PAD + text_w(&a.title, FONT + 1.0) + 2.0 * PAD;
        scene.shapes.push(Shape::Text {
            x: ax,
            y: y + 17.0,
            size: SMALL,
            text: a.args.join(", "),
            color: "#444444",
            bold: false,
            italic: false,
            middle: false,
        });
    }
    if !a.parts.is_empty() {
        scene.shapes.push(Shape::Text {
            x: x + PAD,
            y: y + 33.0,
            size: SMALL,
            text: parts_line(a),
            color: "#444444",
            bold: false,
            italic: false,
            middle: false,
        });
    }
    for (li, l) in a.layers.iter().enumerate() {
        draw_layer(scene, l, &s.layers[li], x + PAD, y + s.layer_y[li]);
    }
}

fn text(scene: &mut Scene, x: f64, y: f64, size: f64, s: String, color: &'static str) {
    if s.is_empty() {
        return;
    }
    scene.shapes.push(Shape::Text { x, y, size, text: s, color, bold: false, italic: false, middle: false });
}

fn draw_layer(scene: &mut Scene, l: &LayerBox, ls: &LayerSize, x: f64, y: f64) {
    scene.shapes.push(Shape::Rect {
        x,
        y,
        w: ls.w,
        h: ls.h,
        rx: 3.0,
        fill: "#ffffff",
        stroke: "#78909c",
        dashed: false,
    });
    scene.shapes.push(Shape::Rect {
        x,
        y,
        w: ls.w,
        h: 20.0,
        rx: 3.0,
        fill: "#e3e8ec",
        stroke: "#78909c",
        dashed: false,
    });
    scene.shapes.push(Shape::Text {
        x: x + PAD,
        y: y + 14.5,
        size: FONT,
        text: layer_title(l),
        color: "#111111",
        bold: true,
        italic: false,
        middle: false,
    });
    let bx = x + ls.sensors_w;
    let ax = bx + ls.behaviors_w + ls.bus_w;
    for (cx, name) in [(x, "sensors"), (bx, "behaviors"), (ax, "actuators")] {
        scene.shapes.push(Shape::Text {
            x: cx + PAD,
            y: y + 33.0,
            size: SMALL,
            text: name.to_string(),
            color: "#78909c",
            bold: false,
            italic: true,
            middle: false,
        });
    }
    for cx in [bx, ax] {
        scene.shapes.push(Shape::Line {
            points: vec![(cx, y + 20.0), (cx, y + ls.h)],
            color: "#cfd8dc",
            dash: 0,
            width: 1.0,
        });
    }
    let row_y = |r: usize| y + LAYER_HEAD + r as f64 * ROW;
    for (r, s) in l.sensors.iter().enumerate() {
        let (b, c) = sensor_badge(s.kind);
        badge(scene, x + PAD, row_y(r), b, c);
        let main = format!("{}: {}", s.name, s.ty);
        let tx = x + PAD + BADGE_W + 4.0;
        text(scene, tx, row_y(r) + 13.0, FONT, main.clone(), "#111111");
        text(scene, tx + text_w(&main, FONT) + 8.0, row_y(r) + 13.0, SMALL, s.detail.clone(), DERIVED_COLOR);
    }
    for (r, b) in l.behaviors.iter().enumerate() {
        let color = if b.follows.is_some() { super::dot::MASTER_COLOR } else { "#111111" };
        scene.shapes.push(Shape::Text {
            x: bx + PAD,
            y: row_y(r) + 13.0,
            size: FONT,
            text: b.name.clone(),
            color,
            bold: true,
            italic: false,
            middle: false,
        });
        let d = behavior_detail(b);
        if !d.is_empty() {
            text(scene, bx + PAD + text_w(&b.name, FONT) + 8.0, row_y(r) + 13.0, SMALL, d, super::dot::MASTER_COLOR);
        }
    }
    for (r, a) in l.actuators.iter().enumerate() {
        let (b, c) = actuator_badge(a.kind);
        badge(scene, ax + PAD, row_y(r), b, c);
        let main = format!("{}: {}", a.name, a.ty);
        let tx = ax + PAD + BADGE_W + 4.0;
        text(scene, tx, row_y(r) + 13.0, FONT, main.clone(), "#111111");
        let color = if a.output.is_some() { super::svg::OUTPUT_COLOR } else { DERIVED_COLOR };
        text(scene, tx + text_w(&main, FONT) + 8.0, row_y(r) + 13.0, SMALL, actuator_detail(a), color);
    }
    // The inhibition ladder.
    let ladder = inhibitors(l);
    if ladder.is_empty() {
        return;
    }
    let mid = |r: usize| row_y(r) + ROW / 2.0;
    let rows: std::collections::BTreeSet<usize> =
        ladder.iter().flat_map(|(k, js)| std::iter::once(*k).chain(js.iter().copied())).collect();
    let right = bx + ls.behaviors_w + ls.bus_w - PAD / 2.0;
    for &r in &rows {
        scene.shapes.push(Shape::Line {
            points: vec![(bx + ls.behaviors_w - 2.0, mid(r)), (right, mid(r))],
            color: "#f2c9c4",
            dash: 0,
            width: 1.0,
        });
    }
    for (k, (&inhibitor, targets)) in ladder.iter().enumerate() {
        let lx = bx + ls.behaviors_w + PAD / 2.0 + k as f64 * BUS + BUS / 2.0;
        let lo = targets.iter().copied().chain([inhibitor]).min().unwrap_or(inhibitor);
        let hi = targets.iter().copied().chain([inhibitor]).max().unwrap_or(inhibitor);
        scene.shapes.push(Shape::Line {
            points: vec![(lx, mid(lo)), (lx, mid(hi))],
            color: dot::INHIBIT_COLOR,
            dash: 0,
            width: 1.5,
        });
        scene.shapes.push(Shape::Dot { x: lx, y: mid(inhibitor), r: 3.0, color: dot::INHIBIT_COLOR });
        for &t in targets {
            scene.shapes.push(Shape::Arrow { x: lx - 4.0, y: mid(t), dx: -1.0, dy: 0.0, color: dot::INHIBIT_COLOR });
        }
    }
}

/// Legend entries: a swatch (badge, line or ladder) and its meaning.
enum Swatch {
    Badge(&'static str, &'static str),
    Line(&'static str, u8),
    Ladder,
    Chip,
}

fn legend_entries() -> Vec<(Swatch, &'static str)> {
    vec![
        (Swatch::Badge("IN", super::svg::INPUT_COLOR), "physical sensor, with its port"),
        (Swatch::Badge("AGG", dot::AGGREGATE_COLOR), "sensor aggregated from the layer below"),
        (Swatch::Badge("MIR", dot::MIRROR_COLOR), "sensor mirroring an actuator above or of a sibling"),
        (Swatch::Badge("DER", DERIVED_COLOR), "sensor derived within the layer"),
        (Swatch::Badge("CON", super::svg::CONTINUOUS_COLOR), "continuous actuator, gain τ"),
        (Swatch::Badge("DIS", super::svg::DISCRETE_COLOR), "discrete actuator; → port: physical output"),
        (Swatch::Line(dot::MIRROR_COLOR, 1), "mirror: actuator ⇢ mirror sensor below or beside"),
        (Swatch::Line(dot::AGGREGATE_COLOR, 0), "aggregate: lower sensor → sensor above"),
        (Swatch::Ladder, "inhibition: ● inhibitor, ◀ inhibited; all edges, chains expanded"),
        (Swatch::Badge("S", dot::MASTER_COLOR), "slave: uses its master's activation"),
        (Swatch::Chip, "repeated leaf agent: one dashed definition box, one chip per instance"),
    ]
}

const LEGEND_COLS: usize = 2;

/// Width of one legend column: swatch, gap, the longest meaning.
fn legend_col_w() -> f64 {
    legend_entries().iter().map(|(_, m)| text_w(m, SMALL + 1.0)).fold(0.0, f64::max) + 60.0
}

pub(super) fn legend_w() -> f64 {
    LEGEND_COLS as f64 * legend_col_w()
}

/// Draws the legend at (x, y); returns its height.
pub(super) fn legend(scene: &mut Scene, x: f64, y: f64) -> f64 {
    let entries = legend_entries();
    let rows = entries.len().div_ceil(LEGEND_COLS);
    let h = rows as f64 * 18.0 + 12.0;
    scene.shapes.push(Shape::Rect {
        x,
        y,
        w: legend_w(),
        h,
        rx: 4.0,
        fill: "#fcfcfc",
        stroke: "#b0bec5",
        dashed: false,
    });
    for (i, (swatch, meaning)) in entries.into_iter().enumerate() {
        let (col, row) = (i / rows, i % rows);
        let ex = x + 8.0 + col as f64 * legend_col_w();
        let ey = y + 6.0 + row as f64 * 18.0;
        match swatch {
            Swatch::Badge(b, c) => badge(scene, ex, ey, b, c),
            Swatch::Line(c, dash) => {
                scene.shapes.push(Shape::Line {
                    points: vec![(ex, ey + 9.0), (ex + 24.0, ey + 9.0)],
                    color: c,
                    dash,
                    width: 1.3,
                });
                scene.shapes.push(Shape::Arrow { x: ex + 30.0, y: ey + 9.0, dx: 1.0, dy: 0.0, color: c });
            }
            Swatch::Ladder => {
                scene.shapes.push(Shape::Dot { x: ex + 4.0, y: ey + 9.0, r: 3.0, color: dot::INHIBIT_COLOR });
                scene.shapes.push(Shape::Line {
                    points: vec![(ex + 4.0, ey + 9.0), (ex + 26.0, ey + 9.0)],
                    color: dot::INHIBIT_COLOR,
                    dash: 0,
                    width: 1.5,
                });
                scene.shapes.push(Shape::Arrow {
                    x: ex + 26.0,
                    y: ey + 9.0,
                    dx: 1.0,
                    dy: 0.0,
                    color: dot::INHIBIT_COLOR,
                });
            }
            Swatch::Chip => {
                scene.shapes.push(Shape::Rect {
                    x: ex,
                    y: ey + 3.0,
                    w: 30.0,
                    h: 12.0,
                    rx: 3.0,
                    fill: "#f3f7fb",
                    stroke: "#546e7a",
                    dashed: false,
                });
            }
        }
        text(scene, ex + 40.0, ey + 13.0, SMALL + 1.0, meaning.to_string(), "#333333");
    }
    h
}

/// A kind badge (IN, AGG, MIR, ...) of one row at (`x`, `row_y`).
fn badge(scene: &mut Scene, x: f64, row_y: f64, text: &str, color: &'static str) {
    scene.shapes.push(Shape::Rect {
        x,
        y: row_y + 3.0,
        w: BADGE_W,
        h: ROW - 6.0,
        rx: 3.0,
        fill: color,
        stroke: color,
        dashed: false,
    });
    scene.shapes.push(Shape::Text {
        x: x + BADGE_W / 2.0,
        y: row_y + ROW - 6.0,
        size: BADGE,
        text: text.to_string(),
        color: "#ffffff",
        bold: true,
        italic: false,
        middle: true,
    });
}
