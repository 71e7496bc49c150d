//! SVG backend of the plot scene.
//!
//! Guarantees: a standalone SVG 1.1 document; coordinates printed with one decimal, text
//! XML-escaped; same scene, same bytes.

use std::fmt::Write;

use super::scene::{Anchor, Scene, Shape};

/// The scene as an SVG document.
pub fn render(scene: &Scene) -> String {
    let mut out = String::new();
    // Writing to a String cannot fail; `let _` keeps that visible.
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="DejaVu Sans Mono, monospace">"#,
        w = scene.width,
        h = scene.height
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="{}"/>"#, scene.background.hex());
    for shape in &scene.shapes {
        match shape {
            Shape::Rect { x, y, w, h, color } => {
                let _ = writeln!(
                    out,
                    r#"<rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" fill="{}"/>"#,
                    color.hex()
                );
            }
            Shape::Line { x1, y1, x2, y2, color } => {
                let _ = writeln!(
                    out,
                    r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="{}" stroke-width="1"/>"#,
                    color.hex()
                );
            }
            Shape::Steps { xs, ys, x_end, base, fill, stroke } => {
                let (Some(&x0), Some(&y0)) = (xs.first(), ys.first()) else {
                    continue;
                };
                // H then V: sample-and-hold steps, not interpolation.
                let mut d = format!("M{x0:.1} {y0:.1}");
                for (x, y) in xs.iter().zip(ys).skip(1) {
                    let _ = write!(d, " H{x:.1} V{y:.1}");
                }
                let _ = write!(d, " H{x_end:.1}");
                if let Some(fill) = fill {
                    let _ = writeln!(out, r#"<path d="{d} V{base:.1} H{x0:.1} Z" fill="{}"/>"#, fill.hex());
                }
                if let Some(stroke) = stroke {
                    let _ =
                        writeln!(out, r#"<path d="{d}" fill="none" stroke="{}" stroke-width="1.5"/>"#, stroke.hex());
                }
            }
            Shape::Text { x, y, size, anchor, text, color } => {
                let anchor = match anchor {
                    Anchor::Start => "start",
                    Anchor::Middle => "middle",
                    Anchor::End => "end",
                };
                let _ = writeln!(
                    out,
                    r#"<text x="{x:.1}" y="{y:.1}" font-size="{}" text-anchor="{anchor}" fill="{}">{}</text>"#,
                    size.svg_px(),
                    color.hex(),
                    escape(text)
                );
            }
        }
    }
    out.push_str("</svg>\n");
    out
}

fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            c if c.is_control() => {}
            c => s.push(c),
        }
    }
    s
}
