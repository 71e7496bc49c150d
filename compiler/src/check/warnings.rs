//! Warnings: things that are legal but almost certainly not meant.
//!
//! W0501 an actuator that no behavior writes; W0502 a sensor that nothing reads (in its layer,
//! by an aggregate above, or as a mirror source); W0503 a behavior whose activation is the
//! constant 0 (it can never act).

use crate::check::Env;
use crate::check::agents::SensorUse;
use crate::check::consts;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;

pub fn layer(
    diags: &mut Diagnostics,
    layer: &ast::Layer,
    actuators: &[ActuatorDef],
    behaviors: &[BehaviorDef],
    env: &Env,
) {
    for (i, a) in actuators.iter().enumerate() {
        let written = behaviors.iter().any(|b| b.targets.iter().any(|t| t.actuator.index() == i));
        if !written {
            let name_span = layer.decls.iter().find_map(|d| match d {
                ast::Decl::Actuator(x) if x.name.name == a.name => Some(x.name.span),
                _ => None,
            });
            diags.push(
                Diagnostic::warning(
                    Code::ActuatorNeverWritten,
                    format!("actuator `{}` is never written", a.name),
                    name_span.unwrap_or(a.span),
                    "no behavior writes this actuator",
                )
                .with_note("it keeps its default value forever")
                .with_help(format!("write it from a behavior (`{} <- ...;`) or remove it", a.name)),
            );
        }
    }
    for b in behaviors {
        let Some(act) = &b.activation else { continue };
        if let Some(v) = consts::eval_real(act, env)
            && v <= 0.0
        {
            diags.push(
                Diagnostic::warning(
                    Code::ActivationAlwaysZero,
                    format!("behavior `{}` can never become active", b.name),
                    act.span,
                    "this activation is always 0",
                )
                .with_note("activations are clamped to [0, 1]; a behavior with activation 0 has no effect")
                .with_help("give it an activation that depends on the sensors, or remove the behavior"),
            );
        }
    }
}

/// W0502 over all agents: a sensor is used if its layer reads it or a layer above aggregates it.
pub fn unused_sensors(diags: &mut Diagnostics, agents: &[Option<AgentDef>], uses: &[Option<SensorUse>]) {
    let mut used: Vec<Vec<Vec<bool>>> = uses
        .iter()
        .map(|u| u.as_ref().map_or(Vec::new(), |u| u.iter().map(|l| l.iter().map(|(r, _)| *r).collect()).collect()))
        .collect();
    for agent in agents.iter().flatten() {
        for layer in &agent.layers {
            for state in &layer.states {
                let StateSlot::Aggregate { source, .. } = state else {
                    continue;
                };
                let (target_agent, target_layer, sensor) = match source {
                    LowerSource::Part { part, sensor } => {
                        let Some(p) = agent.parts.get(part.index()) else {
                            continue;
                        };
                        let Some(Some(child)) = agents.get(p.agent.index()) else {
                            continue;
                        };
                        (p.agent.index(), child.layers.len().saturating_sub(1), *sensor)
                    }
                    LowerSource::Layer { layer, sensor } => {
                        let Some(id) = agents.iter().position(|a| a.as_ref().is_some_and(|a| std::ptr::eq(a, agent)))
                        else {
                            continue;
                        };
                        (id, *layer as usize, *sensor)
                    }
                };
                if let Some(flag) = used
                    .get_mut(target_agent)
                    .and_then(|a| a.get_mut(target_layer))
                    .and_then(|l| l.get_mut(sensor.index()))
                {
                    *flag = true;
                }
            }
        }
    }
    // A mirror that a mirror below passes on (language.md §9.3) is read by that one.
    for (ai, agent) in agents.iter().enumerate() {
        let Some(agent) = agent else { continue };
        let mut mark = |target: usize, layer: usize, name: &str| {
            let Some(Some(def)) = agents.get(target) else { return };
            let Some(l) = def.layers.get(layer) else { return };
            let Some(si) = l.sensors.iter().position(|s| s.name == name && matches!(s.kind, SensorKind::Mirror { .. }))
            else {
                return;
            };
            if let Some(flag) = used.get_mut(target).and_then(|a| a.get_mut(layer)).and_then(|l| l.get_mut(si)) {
                *flag = true;
            }
        };
        for (li, layer) in agent.layers.iter().enumerate() {
            for s in &layer.sensors {
                if let SensorKind::Mirror { actuator: Some(a) } = &s.kind
                    && li + 1 < agent.layers.len()
                {
                    mark(ai, li + 1, a);
                }
            }
        }
        for part in &agent.parts {
            let Some(Some(child)) = agents.get(part.agent.index()) else { continue };
            for (_, source) in &part.bindings {
                if let BindingSource::Parent(a) = source {
                    mark(ai, 0, a);
                }
            }
            if let Some(top) = child.layers.last() {
                for s in &top.sensors {
                    if let SensorKind::Mirror { actuator: Some(a) } = &s.kind {
                        mark(ai, 0, a);
                    }
                }
            }
        }
    }
    for (ai, agent) in agents.iter().enumerate() {
        let (Some(agent), Some(use_)) = (agent, &uses[ai]) else {
            continue;
        };
        for (li, layer) in agent.layers.iter().enumerate() {
            for (si, sensor) in layer.sensors.iter().enumerate() {
                if used[ai][li][si] {
                    continue;
                }
                let span = use_[li][si].1;
                diags.push(
                    Diagnostic::warning(
                        Code::SensorNeverRead,
                        format!("sensor `{}` is never read", sensor.name),
                        span,
                        "nothing reads this sensor",
                    )
                    .with_note(format!(
                        "not in layer `{}` of `{}`, and not by an aggregate of a layer above",
                        layer.name, agent.name
                    ))
                    .with_help("use it, or remove it"),
                );
            }
        }
    }
}
