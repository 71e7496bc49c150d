//! Sensor order and phases within a layer.
//!
//! Guarantees: a dependency cycle among sensors that does not pass through `prev` is reported
//! (E0408) with every read of one concrete cycle; each sensor is classified as sensed (phase 1,
//! bottom-up) or acted (phase 2, top-down: it depends on a mirror); `sensor_order` lists the
//! derived sensors in an order that computes every sensor after what it reads, sensed first;
//! `prev` of a sensor without an initial value is reported (E0413).

use crate::check::inhibition::{shortest_cycle, strongly_connected};
use crate::check::layer::{LayerCx, SensorDecl};
use crate::diagnostics::{Code, Diagnostic};
use crate::hir::*;
use crate::parse::ast;

pub fn finish(cx: &mut LayerCx<'_>, layer: &ast::Layer) -> (Vec<SensorDef>, Vec<SensorId>) {
    let n = cx.sensors.len();
    let adjacency: Vec<Vec<usize>> = cx
        .sensors
        .iter()
        .map(|s| {
            let mut reads: Vec<usize> = s.reads.iter().map(|(r, _)| r.index()).collect();
            reads.sort_unstable();
            reads.dedup();
            reads
        })
        .collect();
    let name = |cx: &LayerCx<'_>, i: usize| cx.sensors[i].name().to_string();
    let mut in_cycle = vec![false; n];
    for component in strongly_connected(&adjacency) {
        let start = component[0];
        if component.len() == 1 && !adjacency[start].contains(&start) {
            continue;
        }
        for &c in &component {
            in_cycle[c] = true;
        }
        let cycle = shortest_cycle(&adjacency, &component, start);
        let mut reads = Vec::new();
        for w in cycle.windows(2) {
            let span = cx.sensors[w[0]].reads.iter().find(|(r, _)| r.index() == w[1]).map(|(_, s)| *s);
            if let Some(span) = span {
                reads.push((w[0], w[1], span));
            }
        }
        let Some(&(a0, b0, s0)) = reads.first() else {
            continue;
        };
        let path = cycle.iter().map(|&i| name(cx, i)).collect::<Vec<_>>().join(" → ");
        let label = |cx: &LayerCx<'_>, a: usize, b: usize| {
            if a == b {
                format!("`{}` reads itself", name(cx, a))
            } else {
                format!("`{}` reads `{}`", name(cx, a), name(cx, b))
            }
        };
        let mut d = Diagnostic::error(
            Code::SensorCycle,
            format!("sensors of layer `{}` depend on each other in a cycle", layer.name.name),
            s0,
            label(cx, a0, b0),
        );
        for &(a, b, s) in &reads[1..] {
            d = d.with_label(s, label(cx, a, b));
        }
        d = d
            .with_note(format!("cycle: {path}"))
            .with_note("every sensor is computed once per step from values that are already known")
            .with_help("break the cycle with `prev(...)` (the value of the previous step, which needs `init`)");
        cx.diags.push(d);
    }

    // Phases, in dependency order (post-order DFS without recursion).
    let mut order = Vec::with_capacity(n);
    let mut state = vec![0u8; n]; // 0 new, 1 on the path, 2 done
    for root in 0..n {
        if state[root] != 0 {
            continue;
        }
        let mut work = vec![(root, 0usize)];
        state[root] = 1;
        while let Some(&mut (v, ref mut child)) = work.last_mut() {
            if let Some(&w) = adjacency[v].get(*child) {
                *child += 1;
                if state[w] == 0 {
                    state[w] = 1;
                    work.push((w, 0));
                }
                continue;
            }
            state[v] = 2;
            order.push(v);
            work.pop();
        }
    }
    let mut phase = vec![Phase::Sensed; n];
    for &v in &order {
        let acted = matches!(cx.sensors[v].decl, SensorDecl::Mirror(_))
            || adjacency[v].iter().any(|&w| phase[w] == Phase::Acted);
        if acted {
            phase[v] = Phase::Acted;
        }
    }

    for i in 0..n {
        let slot = &cx.sensors[i];
        if slot.init.is_none()
            && let Some(&first_use) = slot.prev_uses.first()
        {
            let sensor_name = name(cx, i);
            let decl_span = match slot.decl {
                SensorDecl::Input(x) => x.span,
                SensorDecl::Mirror(x) => x.span,
                SensorDecl::Derived(x) => x.span,
            };
            let d = Diagnostic::error(
                Code::PrevWithoutInit,
                format!("`prev({sensor_name})` needs an initial value"),
                first_use,
                "used here",
            )
            .with_label(decl_span, format!("`{sensor_name}` has no `init`"))
            .with_note("at the first step there is no previous value")
            .with_help(format!("add `init <value>` to the declaration of `{sensor_name}`"));
            cx.diags.push(d);
        }
    }

    let mut derived_order: Vec<usize> =
        order.into_iter().filter(|&v| matches!(cx.sensors[v].decl, SensorDecl::Derived(_)) && !in_cycle[v]).collect();
    derived_order.sort_by_key(|&v| phase[v] == Phase::Acted);
    let sensor_order = derived_order.into_iter().map(|v| SensorId(v as u32)).collect();

    let sensors = (0..n)
        .map(|i| {
            let slot = &mut cx.sensors[i];
            let ty = slot.ty.unwrap_or(Ty::Error);
            let name = slot.name().to_string();
            let (span, kind) = match slot.decl {
                SensorDecl::Input(x) => {
                    let (port, index) = slot.port.take().unwrap_or((PortId(u32::MAX), None));
                    (x.span, SensorKind::Input { port, index })
                }
                SensorDecl::Mirror(x) => {
                    (x.span, SensorKind::Mirror { actuator: x.actuator.as_ref().map(|a| a.name.clone()) })
                }
                SensorDecl::Derived(x) => {
                    let value = slot.value.take().unwrap_or_else(|| TExpr::error(x.span));
                    (x.span, SensorKind::Derived { value })
                }
            };
            SensorDef { name, ty, kind, init: slot.init.take(), phase: phase[i], prev_depth: slot.prev_depth, span }
        })
        .collect();
    (sensors, sensor_order)
}
