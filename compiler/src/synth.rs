//! Synthetic programs of any size, for benchmarks and scaling tests.
//!
//! [`program`] writes a valid program with `behaviors` behaviors (ten per agent) in a chain of
//! agents, each aggregating a sensor of its part below and mirroring nothing, about ten lines
//! per behavior. It exercises every pass: sensors with `prev`, aggregates, timers, inhibition
//! chains, discrete and continuous actuators, an instance walk over all agents.
//! [`priority_chain`] writes one layer whose behaviors form one long `priority` chain.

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
            // Gains of unrelated writers sum to at most 1 (W0504).
            let _ = writeln!(s, "            speed <- [w, {b}.0 * 0.01, sin(active_time)] tau 0.{};", b % 5 + 1);
            s.push_str("            let d = trend * w + 0.01 * out;\n");
            let _ = writeln!(s, "            gaze <- clamp(d * {b}.0, -1.0, 1.0);");
            // B9 inhibits B0, so they never tie (W0506).
            if b % 9 == 0 {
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

/// Source text of a valid program with one layer of `behaviors` behaviors in one priority chain
/// `B0 > B1 > ...`, every behavior writing the same actuator: the worst case for inhibition.
pub fn priority_chain(behaviors: usize) -> String {
    let n = behaviors.max(1);
    let mut s = String::with_capacity(n * 80 + 400);
    s.push_str("//! Synthetic priority chain.\n\nhardware {\n    in reading: real;\n}\n\n");
    s.push_str("agent Chain {\n    layer main period 12 ms {\n        input level = reading;\n");
    s.push_str("        actuator out: real = 0.0 tau 0.5;\n");
    for b in 0..n {
        let _ = writeln!(
            s,
            "        behavior B{b} {{ activation = ramp(level, {}.0, {}.0); out <- {b}.0; }}",
            b % 7,
            b % 7 + 1
        );
    }
    s.push_str("        priority ");
    for b in 0..n {
        if b > 0 {
            s.push_str(" > ");
        }
        let _ = write!(s, "B{b}");
    }
    s.push_str(";\n    }\n}\n\nprogram Chained {\n    period 12 ms;\n    root chain: Chain;\n}\n");
    s
}

/// Source text of a valid program of `layers` agents, each one layer of 2 to 9 behaviors with
/// random (seeded) `priority` chains and `inhibit` statements, acyclic by construction (every
/// statement follows one random priority order of the layer), overlapping and repeating edges;
/// the desired activation of behavior `k` of the program is the input `desired[k]`.
pub fn inhibition_layers(seed: u64, layers: usize) -> String {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = |bound: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % bound.max(1) as u64) as usize
    };
    let mut body = String::new();
    let mut total = 0;
    for l in 0..layers {
        let n = 2 + next(8);
        let _ = writeln!(body, "agent L{l} {{\n    layer main period 12 ms {{");
        for b in 0..n {
            let _ = writeln!(body, "        input d{b} = desired[{}];", total + b);
        }
        for b in 0..n {
            let _ = writeln!(body, "        behavior B{b} {{ activation = d{b}; }}");
        }
        // One priority order for the layer; every statement goes down it.
        let mut order: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            order.swap(i, next(i + 1));
        }
        let name = |i: usize| format!("B{}", order[i]);
        for _ in 0..next(4) {
            let mut picked: Vec<usize> = (0..n).filter(|_| next(2) == 0).collect();
            if picked.len() < 2 {
                picked = vec![0, n - 1];
            }
            let chain: Vec<String> = picked.into_iter().map(name).collect();
            let _ = writeln!(body, "        priority {};", chain.join(" > "));
        }
        for _ in 0..next(3) {
            let split = 1 + next(n - 1);
            let by: Vec<String> = (0..split).filter(|_| next(2) == 0).map(name).collect();
            let targets: Vec<String> = (split..n).filter(|_| next(2) == 0).map(name).collect();
            if !by.is_empty() && !targets.is_empty() {
                let _ = writeln!(body, "        inhibit {} by {};", targets.join(", "), by.join(", "));
            }
        }
        body.push_str("    }\n}\n\n");
        total += n;
    }
    let mut s = format!("//! Random inhibition layers (seed {seed}): `nbh_compiler::synth::inhibition_layers`.\n\n");
    let _ = writeln!(s, "hardware {{\n    in desired[{}]: real;\n}}\n", total.max(1));
    s.push_str(&body);
    s.push_str("agent Root {\n");
    for l in 0..layers {
        let _ = writeln!(s, "    part l{l}: L{l};");
    }
    s.push_str("    layer main period 12 ms { }\n}\n\nprogram P { root top: Root; }\n");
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

    #[test]
    fn random_inhibition_layers_check_clean() {
        for seed in 0..50 {
            let text = super::inhibition_layers(seed, 4);
            let checked = crate::check_sources(&[("random.nbh", &text)]);
            assert!(checked.diagnostics.is_empty(), "seed {seed}: {:?}\n{text}", checked.diagnostics);
        }
    }

    #[test]
    fn priority_chains_check_clean() {
        let text = super::priority_chain(50);
        let checked = crate::check_sources(&[("chain.nbh", &text)]);
        assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics);
        assert_eq!(checked.hir.agents[0].layers[0].behaviors.len(), 50);
    }
}
