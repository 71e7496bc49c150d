//! The [`Graph`] as Graphviz DOT: one cluster per agent instance, one node per layer.
//!
//! Guarantees: the output is valid DOT (identifiers are generated, every label is escaped for
//! HTML-like labels), deterministic (model order only) and complete: every box, layer row,
//! inhibition edge, mirror link, aggregate link and master/slave relation of the model is in it.
//! A layer is a cluster around one HTML-table node with the three columns of Fig. 5
//! (sensors | behaviors | actuators), each row a port; links attach to the rows. Aggregate links are written
//! parent → child with `dir=back`, so Graphviz ranks parents above children (as in Fig. 9)
//! while the arrow still points up, from the sensor read to the sensor computed.

use std::fmt::Write;

use super::{AgentBox, Column, Graph, LayerBox, LinkKind, Port, show_period};

pub const MIRROR_COLOR: &str = "#1f6fb4";
pub const AGGREGATE_COLOR: &str = "#c25e00";
pub const INHIBIT_COLOR: &str = "#c0392b";
pub const MASTER_COLOR: &str = "#7d3c98";

/// Writes `graph` as DOT.
pub fn render(graph: &Graph) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph {} {{", quote(&graph.title));
    let title = format!("<b>{}</b><br/>{}", html(&graph.title), html(&graph.subtitle));
    let _ = writeln!(
        out,
        "  graph [rankdir=TB, newrank=true, compound=true, fontname=\"Helvetica\", fontsize=12, labelloc=t, \
         nodesep=0.3, ranksep=0.7, label=<{title}>];"
    );
    out.push_str("  node [shape=plaintext, fontname=\"Helvetica\", fontsize=10];\n");
    out.push_str("  edge [fontname=\"Helvetica\", fontsize=9];\n");
    legend(&mut out);
    for (i, a) in graph.agents.iter().enumerate() {
        match a.group {
            None => agent_cluster(&mut out, &format!("a{i}"), a),
            Some(_) => chip(&mut out, i, a),
        }
    }
    // Part edges: parent cluster → child, so the instance tree reads top to bottom.
    for (i, a) in graph.agents.iter().enumerate() {
        for &c in &a.children {
            let (from, to) = (anchor(graph, i), anchor(graph, c));
            let _ = writeln!(out, "  {from} -> {to} [style=invis];");
        }
    }
    for (i, a) in graph.agents.iter().enumerate() {
        if a.group.is_none() {
            inhibitions(&mut out, &format!("a{i}"), a);
        }
    }
    // Templates sit in their group's rank: below the parent of the first member.
    for group in &graph.groups {
        if let Some(parent) = group.members.first().and_then(|&m| graph.agents.get(m)).and_then(|m| m.parent) {
            let _ = writeln!(out, "  {} -> {} [style=invis];", anchor(graph, parent), anchor(graph, group.template));
        }
    }
    for link in &graph.links {
        let (from, to) = (endpoint(graph, link.from), endpoint(graph, link.to));
        match link.kind {
            LinkKind::Mirror => {
                // A mirror of a sibling's actuator must not rank one sibling above the other.
                let sideways = link.from.agent != link.to.agent
                    && graph.agents.get(link.to.agent).is_some_and(|a| a.parent != Some(link.from.agent));
                let extra = if sideways { ", constraint=false" } else { "" };
                let _ = writeln!(out, "  {from} -> {to} [style=dashed, color=\"{MIRROR_COLOR}\"{extra}];");
            }
            LinkKind::Aggregate => {
                let op = link.op.unwrap_or("");
                let _ = writeln!(
                    out,
                    "  {to} -> {from} [dir=back, color=\"{AGGREGATE_COLOR}\", fontcolor=\"{AGGREGATE_COLOR}\", label=\"{op}\"];"
                );
            }
        }
    }
    for m in &graph.masters {
        let (from, to) = (endpoint(graph, m.master), endpoint(graph, m.slave));
        let _ = writeln!(out, "  {from} -> {to} [style=dotted, color=\"{MASTER_COLOR}\", constraint=false];");
    }
    out.push_str("}\n");
    out
}

fn legend(out: &mut String) {
    let row = |swatch: String, text: &str| {
        format!("<tr><td align=\"left\">{swatch}</td><td align=\"left\">{}</td></tr>", html(text))
    };
    let badge = |b: &str, c: &str| format!("<font color=\"{c}\"><b>{b}</b></font>");
    let rows = [
        row(badge("IN", super::svg::INPUT_COLOR), "physical sensor, with its port"),
        row(badge("AGG", AGGREGATE_COLOR), "aggregated from the layer below"),
        row(badge("MIR", MIRROR_COLOR), "mirror of an actuator of the layer above or of a sibling"),
        row(badge("DER", super::svg::DERIVED_COLOR), "derived from this layer's sensors"),
        row(badge("CON", super::svg::CONTINUOUS_COLOR), "continuous actuator, with its gain τ"),
        row(badge("DIS", super::svg::DISCRETE_COLOR), "discrete actuator (strongest writer wins)"),
        row(badge("→ port", super::svg::OUTPUT_COLOR), "physical output"),
        row(badge("⇢", MIRROR_COLOR), "dashed: actuator → mirror sensor below or beside"),
        row(badge("→", AGGREGATE_COLOR), "aggregate: lower sensor → sensor above"),
        row(badge("→", INHIBIT_COLOR), "inhibitor → inhibited; every edge, chains expanded"),
        row(badge("⇢", MASTER_COLOR), "dotted: master → slave (slave uses the master's activation)"),
    ];
    let _ = writeln!(
        out,
        "  subgraph cluster_legend {{\n    label=\"legend\"; style=\"rounded,dashed\"; color=\"#999999\";\n    \
         legend [label=<<table border=\"0\" cellspacing=\"0\" cellpadding=\"2\">{}</table>>];\n  }}",
        rows.concat()
    );
}

/// The node a box is reached by: its top layer, or its chip.
fn anchor(graph: &Graph, agent: usize) -> String {
    match graph.agents.get(agent) {
        Some(a) if a.group.is_some() => format!("c{agent}"),
        Some(a) => format!("a{agent}_l{}", a.layers.len().saturating_sub(1)),
        None => "legend".to_string(),
    }
}

/// A row of a layer node (`a3_l0:s2`), or the chip of a compact instance.
fn endpoint(graph: &Graph, p: Port) -> String {
    if graph.agents.get(p.agent).is_some_and(|a| a.group.is_some()) {
        return format!("c{}", p.agent);
    }
    let side = match p.column {
        Column::Sensor => format!("s{}:w", p.row),
        Column::Behavior => format!("b{}", p.row),
        Column::Actuator => format!("a{}:e", p.row),
    };
    format!("a{}_l{}:{side}", p.agent, p.layer)
}

fn agent_cluster(out: &mut String, id: &str, a: &AgentBox) {
    let mut label = format!("<b>{}</b>", html(&a.title));
    if !a.args.is_empty() {
        let _ = write!(label, "<br/>({})", html(&a.args.join(", ")));
    }
    if !a.parts.is_empty() {
        let _ = write!(label, "<br/>parts: {}", html(&a.parts.join(", ")));
    }
    let _ = writeln!(out, "  subgraph cluster_{id} {{");
    let _ = writeln!(out, "    label=<{label}>; style=rounded; color=\"#555555\"; tooltip={};", quote(&a.path));
    // Top layer first, chained invisibly so layers stack top to bottom as in Fig. 5.
    for (li, l) in a.layers.iter().enumerate().rev() {
        let n = format!("{id}_l{li}");
        let _ = writeln!(
            out,
            "    subgraph cluster_{n} {{\n      label=<<b>{}</b> · {}>; style=filled; fillcolor=\"#f4f6f8\"; color=\"#90a4ae\";",
            html(&l.name),
            html(&show_period(l.period_us))
        );
        // One node, so the columns keep their order: sensors | behaviors | actuators.
        let [sensors, behaviors, actuators] = columns(l);
        let _ = writeln!(
            out,
            "      {n} [label=<<table border=\"0\" cellspacing=\"6\"><tr><td valign=\"top\">{sensors}</td>\
             <td valign=\"top\">{behaviors}</td><td valign=\"top\">{actuators}</td></tr></table>>];"
        );
        out.push_str("    }\n");
    }
    for li in (1..a.layers.len()).rev() {
        let _ = writeln!(out, "    {id}_l{li} -> {id}_l{} [style=invis];", li - 1);
    }
    out.push_str("  }\n");
}

/// The three columns of a layer as HTML tables, one row (and port) per item.
fn columns(l: &LayerBox) -> [String; 3] {
    let column = |title: &str, rows: Vec<(String, String)>| {
        let mut c = String::from(
            "<table border=\"0\" cellborder=\"1\" cellspacing=\"0\" cellpadding=\"2\" bgcolor=\"#ffffff\">",
        );
        let _ = write!(c, "<tr><td><i>{title}</i></td></tr>");
        if rows.is_empty() {
            c.push_str("<tr><td>–</td></tr>");
        }
        for (port, text) in rows {
            let _ = write!(c, "<tr><td port=\"{port}\" align=\"left\">{text}</td></tr>");
        }
        c.push_str("</table>");
        c
    };
    let sensors = l
        .sensors
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (b, c) = super::svg::sensor_badge(s.kind);
            (format!("s{i}"), row_text(b, c, &format!("{}: {}", s.name, s.ty), &s.detail))
        })
        .collect();
    let behaviors = l
        .behaviors
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let detail = match (&b.follows, b.slaves) {
                (Some(m), _) => format!("slave of {m}"),
                (None, 0) => String::new(),
                (None, n) => format!("master of {n}"),
            };
            (format!("b{i}"), row_text("", "", &b.name, &detail))
        })
        .collect();
    let actuators = l
        .actuators
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let (b, c) = super::svg::actuator_badge(a.kind);
            let mut detail = a.detail.clone();
            if let Some(o) = &a.output {
                let _ = write!(detail, " → {o}");
            }
            (format!("a{i}"), row_text(b, c, &format!("{}: {}", a.name, a.ty), &detail))
        })
        .collect();
    [column("sensors", sensors), column("behaviors", behaviors), column("actuators", actuators)]
}

fn row_text(badge: &str, color: &str, main: &str, detail: &str) -> String {
    let mut s = String::new();
    if !badge.is_empty() {
        let _ = write!(s, "<font color=\"{color}\"><b>{badge}</b></font> ");
    }
    s.push_str(&html(main));
    if !detail.is_empty() {
        let _ = write!(s, " <font color=\"#666666\">{}</font>", html(detail));
    }
    s
}

fn chip(out: &mut String, i: usize, a: &AgentBox) {
    let mut lines = vec![format!("<b>{}</b>", html(&a.title))];
    if !a.args.is_empty() {
        lines.push(html(&a.args.join(", ")));
    }
    lines.extend(a.ports.iter().chain(&a.mirrors).map(|p| html(p)));
    let _ = writeln!(
        out,
        "  c{i} [shape=box, style=\"rounded\", tooltip={}, label=<{}>];",
        quote(&a.path),
        lines.join("<br/>")
    );
}

fn inhibitions(out: &mut String, id: &str, a: &AgentBox) {
    for (li, l) in a.layers.iter().enumerate() {
        for &(k, j) in &l.inhibitions {
            let _ = writeln!(
                out,
                "  {id}_l{li}:b{k}:e -> {id}_l{li}:b{j}:e [color=\"{INHIBIT_COLOR}\", constraint=false];"
            );
        }
    }
}

/// A DOT double-quoted string.
fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\"").replace('\n', "\\n"))
}

/// Text for an HTML-like label.
fn html(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            c => o.push(c),
        }
    }
    o
}
