//! Synthetic programs of any size, for benchmarks and scaling tests.
//!
//! [`program`] writes a valid program with `behaviors` behaviors (ten per agent) in a chain of
//! agents, each aggregating a sensor of its part below and mirroring nothing, about ten lines
//! per behavior. It exercises every pass: sensors with `prev`, aggregates, timers, inhibition
//! chains, discrete and continuous actuators, an instance walk over all agents.

use std::fmt::Write;

/// Source text of a valid program with `behaviors` behaviors (rounded up to a multiple of 10).
pub fn program(behaviors: usize) -> String {
    let agents = behaviors.div_ceil(10).max(1);
    let mut s = String::with_capacity(agents * 4000);
    s.push_str("//! Synthetic benchmark program.\n\nenum Mode { Idle, Walk, Kick }\n\n");
    s.push_str("hardware {\n    in reading[");
    let _ = write!(s, "{agents}");
    s.push_str("]: real;\n}\n\n");
    for i in 0..agents {
        let _ = writeln!(s, "agent G{i} {{");
        if i > 0 {
            let _ = writeln!(s, "    part below: G{};", i - 1);
        }
        s.push_str("    layer main period 12 ms {\n");
        let _ = writeln!(s, "        input raw = reading[{i}];");
        if i > 0 {
            s.push_str("        sensor low = last(below.out);\n");
        } else {
            s.push_str("        sensor low = raw * 0.5;\n");
        }
        s.push_str("        sensor level = clamp(raw + low, 0.0, 1.0) init 0.0;\n");
        s.push_str("        sensor trend = level - prev(level);\n");
        s.push_str("        sensor rising = hysteresis(trend, -0.01, 0.01);\n");
        s.push_str(
            "        sensor mode = if rising { Mode::Walk } else if level > 0.8 { Mode::Kick } else { Mode::Idle };\n",
        );
        s.push_str("        sensor out = level * 0.9 + 0.1 * trend;\n");
        s.push_str("        sensor calm = since(!rising) > 1.5 && abs(trend) < 0.05;\n");
        s.push_str("        actuator speed: vec3 = [0.0, 0.0, 0.0] tau 0.5;\n");
        s.push_str("        actuator gaze: real = 0.0 tau 0.3;\n");
        s.push_str("        actuator command: Mode = Mode::Idle;\n");
        for b in 0..10 {
            let _ = writeln!(s, "        behavior B{b} {{");
            let _ = writeln!(s, "            let w = ramp(level, {}.0 / 10.0, {}.0 / 10.0);", b, b + 1);
            let _ =
                writeln!(s, "            activation = w * (if rising {{ 1.0 }} else {{ 0.5 }}) + 0.1 * active(B{b})");
            s.push_str("                + (if calm { 0.05 } else { 0.0 });\n");
            let _ = writeln!(s, "            speed <- [w, {b}.0 * 0.01, sin(active_time)] tau 0.{};", b % 9 + 1);
            s.push_str("            let d = trend * w + 0.01 * out;\n");
            let _ = writeln!(s, "            gaze <- clamp(d * {b}.0, -1.0, 1.0);");
            if b % 3 == 0 {
                s.push_str("            command <- mode;\n");
            }
            s.push_str("        }\n");
        }
        s.push_str("        priority B9 > B8 > B7 > B6 > B5;\n");
        s.push_str("        priority B4 > B3 > B2 > B1 > B0;\n");
        s.push_str("        inhibit B0, B1 by B9;\n");
        s.push_str("    }\n}\n\n");
    }
    let _ = writeln!(s, "program Synthetic {{\n    period 12 ms;\n    root top: G{};\n}}", agents - 1);
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn synthetic_programs_check_clean() {
        for n in [10, 30] {
            let text = super::program(n);
            let checked = crate::check_sources(&[("synthetic.nbh", &text)]);
            let rendered = crate::diagnostics::render_human(
                &checked.sources,
                &checked.diagnostics,
                crate::diagnostics::Color::Never,
            );
            assert!(checked.diagnostics.is_empty(), "{rendered}");
            let behaviors: usize = checked.hir.agents.iter().flat_map(|a| &a.layers).map(|l| l.behaviors.len()).sum();
            assert_eq!(behaviors, n);
        }
    }
}
