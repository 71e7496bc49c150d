//! The placed [`Scene`] as a self-contained SVG document, and the colours and badges both
//! drawings use.
//!
//! Guarantees: the output is well-formed XML (every text escaped, every element closed),
//! needs no external program, font file or script, and is byte-identical for the same scene
//! (coordinates are printed with one decimal).

use std::fmt::Write;

use super::layout::{Scene, Shape};
use super::{ActuatorKind, SensorKind};

pub const INPUT_COLOR: &str = "#2e7d32";
pub const DERIVED_COLOR: &str = "#757575";
pub const CONTINUOUS_COLOR: &str = "#6a1b9a";
pub const DISCRETE_COLOR: &str = "#00838f";
pub const OUTPUT_COLOR: &str = "#b71c1c";
/// One monospace stack for every label, so the layout's width estimate holds.
pub const FONT_FAMILY: &str = "DejaVu Sans Mono, Menlo, Consolas, Liberation Mono, monospace";

/// The badge text and colour of a sensor kind.
pub fn sensor_badge(kind: SensorKind) -> (&'static str, &'static str) {
    match kind {
        SensorKind::Input => ("IN", INPUT_COLOR),
        SensorKind::Aggregated => ("AGG", super::dot::AGGREGATE_COLOR),
        SensorKind::Mirror => ("MIR", super::dot::MIRROR_COLOR),
        SensorKind::Derived => ("DER", DERIVED_COLOR),
    }
}

/// The badge text and colour of an actuator kind.
pub fn actuator_badge(kind: ActuatorKind) -> (&'static str, &'static str) {
    match kind {
        ActuatorKind::Continuous => ("CON", CONTINUOUS_COLOR),
        ActuatorKind::Discrete => ("DIS", DISCRETE_COLOR),
    }
}

/// Writes `scene` as an SVG document.
pub fn render(scene: &Scene) -> String {
    let mut o = String::new();
    let (w, h) = (scene.width.ceil(), scene.height.ceil());
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" \
         font-family=\"{FONT_FAMILY}\">"
    );
    let _ = writeln!(o, "<title>{}</title>", xml(&scene.title));
    let _ = writeln!(o, "<rect x=\"0\" y=\"0\" width=\"{w:.0}\" height=\"{h:.0}\" fill=\"#ffffff\"/>");
    for s in &scene.shapes {
        shape(&mut o, s);
    }
    o.push_str("</svg>\n");
    o
}

fn shape(o: &mut String, s: &Shape) {
    match s {
        Shape::Rect { x, y, w, h, rx, fill, stroke, dashed } => {
            let dash = if *dashed { " stroke-dasharray=\"5 3\"" } else { "" };
            let _ = writeln!(
                o,
                "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" rx=\"{rx:.1}\" fill=\"{fill}\" \
                 stroke=\"{stroke}\"{dash}/>"
            );
        }
        Shape::Text { x, y, size, text, color, bold, italic, middle } => {
            let weight = if *bold { " font-weight=\"bold\"" } else { "" };
            let style = if *italic { " font-style=\"italic\"" } else { "" };
            let anchor = if *middle { " text-anchor=\"middle\"" } else { "" };
            let _ = writeln!(
                o,
                "<text x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"{size:.1}\" fill=\"{color}\"{weight}{style}{anchor}>{}</text>",
                xml(text)
            );
        }
        Shape::Line { points, color, dash, width } => {
            let pts: Vec<String> = points.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
            let dash = match dash {
                0 => "",
                1 => " stroke-dasharray=\"6 3\"",
                _ => " stroke-dasharray=\"2 2\"",
            };
            let _ = writeln!(
                o,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"{width:.1}\"{dash}/>",
                pts.join(" ")
            );
        }
        Shape::Dot { x, y, r, color } => {
            let _ = writeln!(o, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{r:.1}\" fill=\"{color}\"/>");
        }
        Shape::Arrow { x, y, dx, dy, color } => {
            // A triangle with its tip at (x, y), pointing along (dx, dy) (a unit axis vector).
            let (l, w) = (7.0, 3.5);
            let (bx, by) = (x - dx * l, y - dy * l);
            let (px, py) = (-dy * w, dx * w);
            let _ = writeln!(
                o,
                "<polygon points=\"{x:.1},{y:.1} {:.1},{:.1} {:.1},{:.1}\" fill=\"{color}\"/>",
                bx + px,
                by + py,
                bx - px,
                by - py
            );
        }
    }
}

/// Text for XML character data and attribute values.
pub fn xml(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            // Control characters are not allowed in XML 1.0 at all.
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}
