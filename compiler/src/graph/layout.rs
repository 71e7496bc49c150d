//! Placing a [`Graph`] on a page: boxes, rows, link routes, the legend, as a [`Scene`].
//!
//! The page reads like the paper's Fig. 9: one band per depth of the instance tree, the root
//! at the top and the leaves at the bottom, parents centred over their parts; each agent box
//! stacks its layers top layer first, each layer has the three columns of Fig. 5. Links run
//! orthogonally: from a row out to a vertical track beside its box (sensors on the left,
//! actuators on the right), along a horizontal track in the channel between the two bands
//! (or between two layers of one box), and into each target row. A link with several targets
//! (`relax` mirrored by six joints) is one line with branches, junctions marked by dots.
//! Inhibition is a ladder right of the behaviors: one vertical line per inhibitor, a dot at
//! the inhibitor's row and an arrowhead at each inhibited row.
//!
//! Guarantees: deterministic (no hashing, no clocks); boxes never overlap (subtrees get
//! disjoint x ranges, bands and channels disjoint y ranges); every vertical track has its own
//! x and every channel track its own y where their extents overlap; box widths come from a
//! conservative estimate of monospace text widths, so labels fit.

use std::collections::BTreeMap;

use super::draw::{draw_box, draw_chip, legend, legend_w, parts_line};
use super::{AgentBox, Column, Graph, LayerBox, LinkKind, Port, dot, show_period};

/// Drawing primitives; coordinates in pixels, y down.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        rx: f64,
        fill: &'static str,
        stroke: &'static str,
        dashed: bool,
    },
    Text {
        x: f64,
        y: f64,
        size: f64,
        text: String,
        color: &'static str,
        bold: bool,
        italic: bool,
        middle: bool,
    },
    /// `dash`: 0 solid, 1 dashed, 2 dotted.
    Line {
        points: Vec<(f64, f64)>,
        color: &'static str,
        dash: u8,
        width: f64,
    },
    Dot {
        x: f64,
        y: f64,
        r: f64,
        color: &'static str,
    },
    /// Arrowhead with its tip at (x, y) pointing along (dx, dy).
    Arrow {
        x: f64,
        y: f64,
        dx: f64,
        dy: f64,
        color: &'static str,
    },
}

/// A placed picture.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub title: String,
    pub width: f64,
    pub height: f64,
    pub shapes: Vec<Shape>,
}

// Text metrics of a monospace font, per pixel of font size, rounded up (DejaVu Sans Mono:
// 0.602), so estimated widths are never short.
pub(super) const EM: f64 = 0.62;
pub(super) const FONT: f64 = 12.0;
pub(super) const SMALL: f64 = 10.0;
pub(super) const BADGE: f64 = 8.5;
pub(super) const ROW: f64 = 18.0;
pub(super) const PAD: f64 = 6.0;
pub(super) const TRACK: f64 = 7.0;
pub(super) const BUS: f64 = 9.0;
pub(super) const GAP: f64 = 28.0;
pub(super) const CHANNEL_PAD: f64 = 14.0;
pub(super) const LAYER_HEAD: f64 = 38.0;
pub(super) const AGENT_HEAD: f64 = 24.0;
pub(super) const BADGE_W: f64 = 26.0;

pub(super) fn text_w(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * EM
}

/// Where a link attaches: a row side of a full box, or the top of a chip.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum End {
    Side { agent: usize, layer: usize, row: usize, right: bool },
    Top { agent: usize },
}

/// The horizontal corridor a net runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Channel {
    /// Below band `d`.
    Band(usize),
    /// Inside a box, below its layer `upper`.
    Inner(usize, usize),
}

struct Net {
    kind: LinkKind,
    src: End,
    dsts: Vec<End>,
    channel: Channel,
}

/// Sizes of one layer box and its column offsets.
pub(super) struct LayerSize {
    pub(super) w: f64,
    pub(super) h: f64,
    pub(super) sensors_w: f64,
    pub(super) behaviors_w: f64,
    pub(super) bus_w: f64,
}

pub(super) fn layer_size(l: &LayerBox) -> LayerSize {
    let row_w = |main: &str, detail: &str, badge: bool| {
        let b = if badge { BADGE_W + 4.0 } else { 0.0 };
        let d = if detail.is_empty() { 0.0 } else { 8.0 + text_w(detail, SMALL) };
        PAD + b + text_w(main, FONT) + d + PAD
    };
    let head = |s: &str| text_w(s, SMALL) + 2.0 * PAD;
    let sensors_w = l
        .sensors
        .iter()
        .map(|s| row_w(&format!("{}: {}", s.name, s.ty), &s.detail, true))
        .fold(head("sensors"), f64::max);
    let behaviors_w =
        l.behaviors.iter().map(|b| row_w(&b.name, &behavior_detail(b), false)).fold(head("behaviors"), f64::max);
    let actuators_w = l
        .actuators
        .iter()
        .map(|a| row_w(&format!("{}: {}", a.name, a.ty), &actuator_detail(a), true))
        .fold(head("actuators"), f64::max);
    let buses = inhibitors(l).len() as f64;
    let bus_w = if buses > 0.0 { buses * BUS + PAD } else { 0.0 };
    let rows = l.sensors.len().max(l.behaviors.len()).max(l.actuators.len()).max(1) as f64;
    let mut w = sensors_w + behaviors_w + bus_w + actuators_w;
    let title_w = text_w(&layer_title(l), FONT) + 2.0 * PAD;
    if title_w > w {
        w = title_w;
    }
    LayerSize { w, h: LAYER_HEAD + rows * ROW + 4.0, sensors_w, behaviors_w, bus_w }
}

pub(super) fn layer_title(l: &LayerBox) -> String {
    format!("layer {} · {}", l.name, show_period(l.period_us))
}

pub(super) fn behavior_detail(b: &super::Behavior) -> String {
    match (&b.follows, b.slaves) {
        (Some(m), _) => format!("slave of {m}"),
        (None, 0) => String::new(),
        (None, 1) => "master of 1 slave".to_string(),
        (None, n) => format!("master of {n} slaves"),
    }
}

pub(super) fn actuator_detail(a: &super::Actuator) -> String {
    match &a.output {
        Some(o) => format!("{} → {o}", a.detail),
        None => a.detail.clone(),
    }
}

/// Inhibitors of a layer in row order, each with the rows it inhibits.
pub(super) fn inhibitors(l: &LayerBox) -> BTreeMap<usize, Vec<usize>> {
    let mut m: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &(k, j) in &l.inhibitions {
        m.entry(k).or_default().push(j);
    }
    m
}

/// Everything known about one box before placing it.
pub(super) struct BoxSize {
    pub(super) w: f64,
    pub(super) h: f64,
    /// y of each layer's top, relative to the box; layers in declaration order.
    pub(super) layer_y: Vec<f64>,
    pub(super) layers: Vec<LayerSize>,
    /// Vertical tracks on the left and right.
    pub(super) left: usize,
    pub(super) right: usize,
}

pub(super) fn chip_lines(a: &AgentBox) -> Vec<String> {
    let mut lines = vec![a.title.clone()];
    if !a.args.is_empty() {
        lines.push(a.args.join(", "));
    }
    lines.extend(a.ports.iter().cloned());
    lines.extend(a.mirrors.iter().cloned());
    lines
}

/// Places `graph` on a page.
pub fn layout(graph: &Graph) -> Scene {
    let n = graph.agents.len();
    let nets = nets(graph);
    // Tracks beside boxes, entries on chips, tracks between layers.
    let mut side_tracks: BTreeMap<(usize, bool), Vec<(usize, usize)>> = BTreeMap::new();
    let mut tops: BTreeMap<usize, Vec<(usize, usize)>> = BTreeMap::new();
    let mut inner: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    for (ni, net) in nets.iter().enumerate() {
        for (ei, end) in std::iter::once(net.src).chain(net.dsts.iter().copied()).enumerate() {
            match end {
                End::Side { agent, right, .. } => side_tracks.entry((agent, right)).or_default().push((ni, ei)),
                End::Top { agent } => tops.entry(agent).or_default().push((ni, ei)),
            }
        }
        if let Channel::Inner(a, l) = net.channel {
            inner.entry((a, l)).or_default().push(ni);
        }
    }
    let sizes: Vec<BoxSize> = (0..n)
        .map(|i| {
            let a = &graph.agents[i];
            let left = side_tracks.get(&(i, false)).map_or(0, Vec::len);
            let right = side_tracks.get(&(i, true)).map_or(0, Vec::len);
            if a.group.is_some() {
                let lines = chip_lines(a);
                let entries = tops.get(&i).map_or(0, Vec::len) as f64;
                let w = lines.iter().map(|l| text_w(l, SMALL) + 2.0 * PAD).fold(entries * 12.0 + 12.0, f64::max);
                return BoxSize {
                    w,
                    h: 8.0 + lines.len() as f64 * 13.0 + 6.0,
                    layer_y: Vec::new(),
                    layers: Vec::new(),
                    left,
                    right,
                };
            }
            let layers: Vec<LayerSize> = a.layers.iter().map(layer_size).collect();
            let mut head = AGENT_HEAD;
            if !a.parts.is_empty() {
                head += 14.0;
            }
            let mut layer_y = vec![0.0; layers.len()];
            let mut y = head;
            for li in (0..layers.len()).rev() {
                layer_y[li] = y;
                y += layers[li].h;
                if li > 0 {
                    let tracks = inner.get(&(i, li)).map_or(0, Vec::len) as f64;
                    y += 2.0 * PAD + tracks * TRACK + 4.0;
                }
            }
            let title_w = text_w(&a.title, FONT + 1.0) + text_w(&a.args.join(", "), SMALL) + 4.0 * PAD;
            let parts_w = if a.parts.is_empty() { 0.0 } else { text_w(&parts_line(a), SMALL) + 2.0 * PAD };
            let w = layers.iter().map(|l| l.w + 2.0 * PAD).fold(title_w.max(parts_w).max(120.0), f64::max);
            BoxSize { w, h: y + PAD, layer_y, layers, left, right }
        })
        .collect();
    let margin = |c: usize| if c == 0 { 0.0 } else { PAD + c as f64 * TRACK };
    let slot_w: Vec<f64> = sizes.iter().map(|s| margin(s.left) + s.w + margin(s.right)).collect();

    // x: tidy tree over the instances; templates and (without a program) definitions are
    // packed per band after it.
    let templates: Vec<usize> = graph.groups.iter().map(|g| g.template).collect();
    let mut x = vec![0.0; n];
    let mut subtree = vec![0.0; n];
    for i in (0..n).rev() {
        let kids: f64 = graph.agents[i].children.iter().map(|&c| subtree[c]).sum::<f64>()
            + GAP * graph.agents[i].children.len().saturating_sub(1) as f64;
        subtree[i] = slot_w[i].max(kids);
    }
    let has_tree = graph.agents.iter().any(|a| !a.children.is_empty());
    let mut band_end: BTreeMap<usize, f64> = BTreeMap::new();
    let mut cursor = GAP;
    if has_tree {
        for i in (0..n).filter(|&i| graph.agents[i].parent.is_none() && !templates.contains(&i)) {
            place(graph, i, cursor, &subtree, &slot_w, &mut x);
            cursor += subtree[i] + GAP;
        }
        for (i, a) in graph.agents.iter().enumerate() {
            let e = band_end.entry(a.depth).or_insert(0.0);
            *e = e.max(x[i] + slot_w[i]);
        }
    }
    for i in (0..n).filter(|&i| !has_tree || templates.contains(&i)) {
        let d = graph.agents[i].depth;
        let start = band_end.get(&d).copied().unwrap_or(0.0) + GAP;
        x[i] = start;
        band_end.insert(d, start + slot_w[i]);
    }
    // The box itself starts after its left margin.
    let bx: Vec<f64> = (0..n).map(|i| x[i] + margin(sizes[i].left)).collect();

    // y: title, legend, then bands separated by channels sized by their tracks.
    let bands = graph.agents.iter().map(|a| a.depth + 1).max().unwrap_or(0);
    let mut band_h = vec![0.0f64; bands];
    for (i, a) in graph.agents.iter().enumerate() {
        band_h[a.depth] = band_h[a.depth].max(sizes[i].h);
    }
    let mut scene = Scene { title: graph.title.clone(), ..Scene::default() };
    let legend_h = legend(&mut scene, GAP, 62.0);
    let ends = |ni: usize| {
        let net: &Net = &nets[ni];
        std::iter::once(net.src).chain(net.dsts.iter().copied()).collect::<Vec<_>>()
    };
    let track_x = |ni: usize, ei: usize| -> f64 {
        let end = ends(ni)[ei];
        match end {
            End::Side { agent, right, .. } => {
                let list = &side_tracks[&(agent, right)];
                let k = list.iter().position(|&p| p == (ni, ei)).unwrap_or(0) as f64;
                if right { bx[agent] + sizes[agent].w + PAD + k * TRACK } else { bx[agent] - PAD - k * TRACK }
            }
            End::Top { agent } => {
                let list = &tops[&agent];
                let k = list.iter().position(|&p| p == (ni, ei)).unwrap_or(0) as f64;
                let step = sizes[agent].w / (list.len() as f64 + 1.0);
                bx[agent] + step * (k + 1.0)
            }
        }
    };
    // Channel tracks: nets whose x extents overlap get different tracks (greedy, in order).
    let mut channel_track: BTreeMap<usize, usize> = BTreeMap::new();
    let mut channel_count = vec![0usize; bands];
    let mut busy: BTreeMap<usize, Vec<(usize, f64, f64)>> = BTreeMap::new();
    for (ni, net) in nets.iter().enumerate() {
        let Channel::Band(d) = net.channel else { continue };
        let xs: Vec<f64> = (0..ends(ni).len()).map(|ei| track_x(ni, ei)).collect();
        let lo = xs.iter().copied().fold(f64::INFINITY, f64::min) - 4.0;
        let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 4.0;
        let tracks = busy.entry(d).or_default();
        let free = |t: usize| tracks.iter().all(|&(tt, l, h)| tt != t || hi < l || lo > h);
        let t = (0..=tracks.len()).find(|&t| free(t)).unwrap_or(tracks.len());
        tracks.push((t, lo, hi));
        channel_track.insert(ni, t);
        if let Some(c) = channel_count.get_mut(d) {
            *c = (*c).max(t + 1);
        }
    }
    let mut band_y = vec![0.0; bands];
    let mut y = 62.0 + legend_h + GAP;
    for d in 0..bands {
        band_y[d] = y;
        y += band_h[d];
        if d + 1 < bands {
            y += 2.0 * CHANNEL_PAD + channel_count[d].saturating_sub(1) as f64 * TRACK;
        }
    }
    scene.height = y + GAP;
    scene.width = band_end.values().copied().fold(cursor, f64::max) + GAP;
    scene.width = scene.width.max(legend_w() + 2.0 * GAP);
    let by: Vec<f64> = graph.agents.iter().map(|a| band_y[a.depth]).collect();

    scene.shapes.push(Shape::Text {
        x: GAP,
        y: 26.0,
        size: 16.0,
        text: graph.title.clone(),
        color: "#111111",
        bold: true,
        italic: false,
        middle: false,
    });
    scene.shapes.push(Shape::Text {
        x: GAP,
        y: 44.0,
        size: SMALL + 1.0,
        text: graph.subtitle.clone(),
        color: "#444444",
        bold: false,
        italic: false,
        middle: false,
    });
    for i in 0..n {
        let a = &graph.agents[i];
        if a.group.is_some() {
            draw_chip(&mut scene, a, bx[i], by[i], &sizes[i]);
        } else {
            draw_box(&mut scene, a, bx[i], by[i], &sizes[i], templates.contains(&i));
        }
    }
    // Nets.
    for (ni, net) in nets.iter().enumerate() {
        let (color, dash) = match net.kind {
            LinkKind::Mirror => (dot::MIRROR_COLOR, 1),
            LinkKind::Aggregate => (dot::AGGREGATE_COLOR, 0),
        };
        let cy = match net.channel {
            Channel::Band(d) => {
                band_y[d] + band_h[d] + CHANNEL_PAD + channel_track.get(&ni).copied().unwrap_or(0) as f64 * TRACK
            }
            Channel::Inner(a, l) => {
                let k = inner[&(a, l)].iter().position(|&x| x == ni).unwrap_or(0) as f64;
                let s = &sizes[a];
                by[a] + s.layer_y[l] + s.layers[l].h + PAD + 2.0 + k * TRACK
            }
        };
        let all = ends(ni);
        let xs: Vec<f64> = (0..all.len()).map(|ei| track_x(ni, ei)).collect();
        let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi > lo {
            scene.shapes.push(Shape::Line { points: vec![(lo, cy), (hi, cy)], color, dash, width: 1.3 });
        }
        for (ei, end) in all.iter().enumerate() {
            let tx = xs[ei];
            let (px, py, into) = endpoint_xy(*end, tx, &bx, &by, &sizes);
            let mut pts = vec![(tx, cy), (tx, py)];
            if (px - tx).abs() > 0.1 {
                pts.push((px, py));
            }
            if ei > 0 {
                // Targets: the arrowhead touches the row (or chip).
                let last = pts.len() - 1;
                let (ax, ay) = pts[last];
                let (fx, fy) = pts[last - 1];
                let (dx, dy) = ((ax - fx).signum(), (ay - fy).signum());
                let (dx, dy) = if into { (dx, 0.0) } else { (0.0, dy) };
                if let Some(p) = pts.last_mut() {
                    p.0 -= dx * 6.0;
                    p.1 -= dy * 6.0;
                }
                scene.shapes.push(Shape::Line { points: pts, color, dash, width: 1.3 });
                scene.shapes.push(Shape::Arrow { x: ax, y: ay, dx, dy, color });
            } else {
                scene.shapes.push(Shape::Line { points: pts, color, dash, width: 1.3 });
                scene.shapes.push(Shape::Dot { x: px, y: py, r: 2.5, color });
            }
            if all.len() > 2 && tx > lo + 0.1 && tx < hi - 0.1 {
                scene.shapes.push(Shape::Dot { x: tx, y: cy, r: 2.5, color });
            }
        }
    }
    scene
}

/// The row point of an end (`tx`: its track, where a chip is entered) and whether the line
/// enters it horizontally.
fn endpoint_xy(end: End, tx: f64, bx: &[f64], by: &[f64], sizes: &[BoxSize]) -> (f64, f64, bool) {
    match end {
        End::Side { agent, layer, row, right } => {
            let s = &sizes[agent];
            let ly = by[agent] + s.layer_y[layer];
            let y = ly + LAYER_HEAD + row as f64 * ROW + ROW / 2.0;
            let x = if right { bx[agent] + PAD + s.layers[layer].w } else { bx[agent] + PAD };
            (x, y, true)
        }
        End::Top { agent } => (tx, by[agent], false),
    }
}

fn place(graph: &Graph, i: usize, x0: f64, subtree: &[f64], slot_w: &[f64], x: &mut [f64]) {
    x[i] = x0 + (subtree[i] - slot_w[i]) / 2.0;
    let kids = &graph.agents[i].children;
    let total: f64 = kids.iter().map(|&c| subtree[c]).sum::<f64>() + GAP * kids.len().saturating_sub(1) as f64;
    let mut cx = x0 + (subtree[i] - total) / 2.0;
    for &c in kids {
        place(graph, c, cx, subtree, slot_w, x);
        cx += subtree[c] + GAP;
    }
}

/// Links grouped into nets: one per source row and channel.
fn nets(graph: &Graph) -> Vec<Net> {
    let end = |p: Port| -> End {
        match graph.agents.get(p.agent) {
            Some(a) if a.group.is_some() => End::Top { agent: p.agent },
            _ => End::Side { agent: p.agent, layer: p.layer, row: p.row, right: p.column == Column::Actuator },
        }
    };
    let mut by_src: BTreeMap<(LinkKind, End, Channel), Vec<End>> = BTreeMap::new();
    let mut order = Vec::new();
    for link in &graph.links {
        let (src, dst) = (end(link.from), end(link.to));
        let channel = if link.from.agent == link.to.agent {
            Channel::Inner(link.from.agent, link.from.layer.max(link.to.layer))
        } else {
            let d = |a: usize| graph.agents.get(a).map_or(0, |a| a.depth);
            Channel::Band(d(link.from.agent).min(d(link.to.agent)))
        };
        let key = (link.kind, src, channel);
        let e = by_src.entry(key).or_default();
        if e.is_empty() {
            order.push(key);
        }
        if !e.contains(&dst) {
            e.push(dst);
        }
    }
    order
        .into_iter()
        .map(|k| Net { kind: k.0, src: k.1, channel: k.2, dsts: by_src.remove(&k).unwrap_or_default() })
        .collect()
}
