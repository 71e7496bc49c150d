//! Agents and the hierarchy between them: parts, layer periods, mirrors, masters and slaves.
//!
//! Guarantees: agents are checked children first, so a parent's aggregates see the checked
//! top layers of its parts; an agent that contains itself (directly or not) is reported once
//! (E0210); within an agent, and from a parent's lowest layer to each part's top layer, every
//! period is an integer multiple (f ≥ 1) of the one below; every mirror names an actuator of
//! the layer directly above with the same type, for every parent that uses the agent; every
//! slave follows an existing behavior of a sibling, in a layer of the same period; mirrors bound
//! to a sibling's actuator are checked by `siblings.rs`; masters, slaves and sibling mirrors
//! among siblings are acyclic (one "acts before" relation between parts).

use std::collections::BTreeMap;

use crate::check::Env;
use crate::check::inhibition::{shortest_cycle, strongly_connected};
use crate::check::layer::{Below, LayerCx, PartBelow, check_layer};
use crate::check::siblings::{SiblingSource, SiblingTarget};
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;
use crate::resolve::Global;
use crate::span::Span;
use crate::suggest;

/// Read flags and name spans of the sensors of each layer, for the unused-sensor warning.
pub type SensorUse = Vec<Vec<(bool, Span)>>;

/// Agents in the order to check them: every agent after the agents of its parts, and per agent
/// whether it contains itself (directly or through others; reported here, E0210).
pub fn order(env: &Env, diags: &mut Diagnostics) -> (Vec<AgentId>, Vec<bool>) {
    let agents = &env.g.agents;
    let adjacency: Vec<Vec<usize>> = agents
        .iter()
        .map(|a| {
            let mut v: Vec<usize> = a
                .parts
                .iter()
                .filter_map(|p| match env.g.lookup(&p.agent.name) {
                    Some(Global::Agent(id)) => Some(id.index()),
                    _ => None,
                })
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    let mut in_cycle = vec![false; agents.len()];
    for component in strongly_connected(&adjacency) {
        let start = component[0];
        if component.len() == 1 && !adjacency[start].contains(&start) {
            continue;
        }
        for &a in &component {
            in_cycle[a] = true;
        }
        let cycle = shortest_cycle(&adjacency, &component, start);
        let path = cycle.iter().map(|&i| agents[i].name.name.as_str()).collect::<Vec<_>>().join(" → ");
        let part_of =
            |a: usize, b: usize| agents[a].parts.iter().find(|p| p.agent.name == agents[b].name.name).map(|p| p.span);
        let Some(first) = part_of(cycle[0], cycle[1]) else {
            continue;
        };
        let mut d = Diagnostic::error(
            Code::RecursiveAgent,
            format!("agent `{}` contains itself", agents[start].name.name),
            first,
            format!("`{}` has a part `{}`", agents[cycle[0]].name.name, agents[cycle[1]].name.name),
        );
        for w in cycle.windows(2).skip(1) {
            if let Some(s) = part_of(w[0], w[1]) {
                d = d.with_label(s, format!("`{}` has a part `{}`", agents[w[0]].name.name, agents[w[1]].name.name));
            }
        }
        d = d
            .with_note(format!("cycle: {path}"))
            .with_help("the agent hierarchy is a tree: joints, body parts, players, team");
        diags.push(d);
    }
    // Post-order: children first; ties in declaration order.
    let mut done = vec![false; agents.len()];
    let mut out = Vec::new();
    for root in 0..agents.len() {
        if done[root] {
            continue;
        }
        let mut work = vec![(root, 0usize)];
        done[root] = true;
        while let Some(&mut (v, ref mut child)) = work.last_mut() {
            if let Some(&w) = adjacency[v].get(*child) {
                *child += 1;
                if !done[w] {
                    done[w] = true;
                    work.push((w, 0));
                }
                continue;
            }
            out.push(AgentId(v as u32));
            work.pop();
        }
    }
    (out, in_cycle)
}

/// Checks named arguments against parameters; returns one expression per parameter, in order.
pub fn named_args(
    cx: &mut LayerCx<'_>,
    callee: &str,
    params: &[(String, Ty)],
    args: &[ast::NamedArg],
    span: Span,
    what: &'static str,
) -> Vec<TExpr> {
    let mut values: Vec<Option<TExpr>> = vec![None; params.len()];
    for a in args {
        if let Some(kw) = a.mirror {
            cx.diags.push(
                Diagnostic::error(
                    Code::BadArguments,
                    format!("`mirror {}` where no mirror can be bound", a.name.name),
                    kw,
                    "no mirror to bind here",
                )
                .with_help(
                    "only the arguments of a `part` bind mirrors (a program's root has no parent, a component has \
                     no mirrors); give parameters as `name = value`",
                ),
            );
            continue;
        }
        match params.iter().position(|(n, _)| *n == a.name.name) {
            Some(i) if values[i].is_some() => {
                cx.diags.push(Diagnostic::error(
                    Code::BadArguments,
                    format!("argument `{}` given twice", a.name.name),
                    a.name.span,
                    "again here",
                ));
            }
            Some(i) => values[i] = Some(cx.constant_expr(&a.value, params[i].1, what)),
            None => {
                let mut d = Diagnostic::error(
                    Code::BadArguments,
                    format!("`{callee}` has no parameter `{}`", a.name.name),
                    a.name.span,
                    "unknown parameter",
                );
                d = match suggest::help(&a.name.name, params.iter().map(|(n, _)| n.as_str())) {
                    Some(h) => d.with_help(h),
                    None if params.is_empty() => d.with_help(format!("`{callee}` takes no parameters")),
                    None => d.with_help(format!(
                        "its parameters are {}",
                        params.iter().map(|(n, _)| format!("`{n}`")).collect::<Vec<_>>().join(", ")
                    )),
                };
                cx.diags.push(d);
            }
        }
    }
    let missing: Vec<&str> =
        params.iter().zip(&values).filter(|(_, v)| v.is_none()).map(|((n, _), _)| n.as_str()).collect();
    if !missing.is_empty() {
        cx.diags.push(
            Diagnostic::error(
                Code::BadArguments,
                format!(
                    "missing argument{} {} for `{callee}`",
                    if missing.len() == 1 { "" } else { "s" },
                    missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", ")
                ),
                span,
                "arguments missing",
            )
            .with_help(format!(
                "give every parameter a value: `{callee}({})`",
                params.iter().map(|(n, _)| format!("{n} = ...")).collect::<Vec<_>>().join(", ")
            )),
        );
    }
    values.into_iter().map(|v| v.unwrap_or_else(|| TExpr::error(span))).collect()
}

/// Checks one agent whose parts' agents are in `built` already (when they could be checked).
pub fn check_agent(
    env: &Env,
    diags: &mut Diagnostics,
    agent: &ast::Agent,
    built: &[Option<AgentDef>],
) -> (AgentDef, SensorUse) {
    let params = crate::check::params(env.g, &agent.params, diags);
    let broken = broken_members(env, agent);
    // A layer that failed to parse was reported as a syntax error.
    if agent.layers.is_empty() && !ast::has(&agent.broken, "layer") {
        diags.push(
            Diagnostic::error(
                Code::AgentWithoutLayers,
                format!("agent `{}` has no layer", agent.name.name),
                agent.name.span,
                "no `layer` in this agent",
            )
            .with_note("every agent has one or more layers; its parent reads its top layer")
            .with_help("add `layer NAME period 12 ms { ... }`"),
        );
    }
    let mut names: BTreeMap<&str, Span> = BTreeMap::new();
    let mut parts = Vec::new();
    for part in &agent.parts {
        if let Some(first) = names.insert(&part.name.name, part.name.span) {
            diags.push(
                Diagnostic::error(
                    Code::DuplicateName,
                    format!("`{}` is declared twice in agent `{}`", part.name.name, agent.name.name),
                    part.name.span,
                    "declared again here",
                )
                .with_label(first, "first declared here")
                .with_help("parts and layers of an agent share one namespace"),
            );
            continue;
        }
        let Some(Global::Agent(child)) = env.g.lookup(&part.agent.name) else {
            if env.g.is_broken(&part.agent.name) {
                continue;
            }
            let mut d = Diagnostic::error(
                Code::UnknownAgent,
                format!("unknown agent `{}`", part.agent.name),
                part.agent.span,
                "not an agent",
            );
            d = match suggest::help(&part.agent.name, env.g.names_of(|g| matches!(g, Global::Agent(_)))) {
                Some(h) => d.with_help(h),
                None => d.with_help("parts are instances of agents defined with `agent NAME { ... }`"),
            };
            diags.push(d);
            continue;
        };
        let child_params: Vec<(String, Ty)> = match &built[child.index()] {
            Some(def) => def.params.clone(),
            // Not checked (it is part of a recursive cycle): resolve its parameter types here.
            None => env.g.agents[child.index()]
                .params
                .iter()
                .map(|p| (p.name.name.clone(), env.g.ty(&p.ty, &mut Diagnostics::new())))
                .collect(),
        };
        let (param_args, bindings) = crate::check::parts::split(env, diags, part, child, &child_params, built);
        let mut cx = LayerCx::constant(env, diags, &params, "an agent argument");
        let args = named_args(&mut cx, &part.agent.name, &child_params, &param_args, part.span, "an agent argument");
        parts.push(PartDef { name: part.name.name.clone(), agent: child, args, bindings, span: part.span });
    }
    for layer in &agent.layers {
        if let Some(first) = names.insert(&layer.name.name, layer.name.span) {
            diags.push(
                Diagnostic::error(
                    Code::DuplicateName,
                    format!("`{}` is declared twice in agent `{}`", layer.name.name, agent.name.name),
                    layer.name.span,
                    "declared again here",
                )
                .with_label(first, "first declared here")
                .with_help("parts and layers of an agent share one namespace"),
            );
        }
    }
    // Periods inside the agent (unless a layer between two failed to parse).
    let layers_known = !ast::has(&agent.broken, "layer");
    for w in agent.layers.windows(2).filter(|_| layers_known) {
        period_pair(
            diags,
            &w[1],
            &format!("layer `{}`", w[1].name.name),
            &w[0],
            &format!("layer `{}`", w[0].name.name),
        );
    }
    let mut layers: Vec<LayerDef> = Vec::new();
    let mut uses = Vec::new();
    for (i, layer) in agent.layers.iter().enumerate() {
        let below = if i == 0 {
            // A part that failed (reported) may be what aggregates read.
            if parts.is_empty() && (agent.incomplete || !broken.is_empty()) {
                Below::Unknown
            } else if parts.is_empty() {
                Below::Nothing
            } else {
                Below::Parts(
                    parts
                        .iter()
                        .enumerate()
                        .map(|(pi, p)| PartBelow {
                            name: p.name.clone(),
                            part: PartId(pi as u32),
                            top: built[p.agent.index()].as_ref().and_then(|a| a.layers.last()),
                            broken: env.g.agents[p.agent.index()].layers.last().map_or(&[], |l| &l.broken),
                        })
                        .collect(),
                )
            }
        } else {
            Below::Layer {
                index: (i - 1) as u32,
                name: layers[i - 1].name.clone(),
                layer: &layers[i - 1],
                broken: &agent.layers[i - 1].broken,
            }
        };
        let (def, used) = check_layer(env, diags, &params, below, broken.clone(), layer);
        layers.push(def);
        uses.push(used);
    }
    (AgentDef { name: agent.name.name.clone(), params, parts, layers, span: agent.span }, uses)
}

/// The parts and layers of `agent` whose declaration failed (reported): parts of an unknown
/// agent and members that did not parse. Checks that would report them as missing stay quiet.
pub fn broken_members(env: &Env, agent: &ast::Agent) -> std::collections::BTreeSet<String> {
    let unknown = agent.parts.iter().filter(|p| !matches!(env.g.lookup(&p.agent.name), Some(Global::Agent(_))));
    let unparsed = agent.broken.iter().filter_map(|b| b.name.as_ref());
    unknown.map(|p| p.name.name.clone()).chain(unparsed.map(|n| n.name.clone())).collect()
}

/// The names of a mirror binding: `[actuator]`, `[part, actuator]` or `[part, layer, actuator]`;
/// `None` for any other expression.
pub fn binding_path(e: &ast::Expr) -> Option<Vec<&ast::Ident>> {
    match &e.kind {
        ast::ExprKind::Name(n) => Some(vec![n]),
        ast::ExprKind::Field(inner, field) => {
            let mut path = binding_path(inner)?;
            if path.len() >= 3 {
                return None;
            }
            path.push(field);
            Some(path)
        }
        _ => None,
    }
}

/// `upper` must run at an integer multiple (≥ 1) of `lower`'s period.
fn period_pair(diags: &mut Diagnostics, upper: &ast::Layer, upper_name: &str, lower: &ast::Layer, lower_name: &str) {
    let (u, l) = (upper.period.micros, lower.period.micros);
    if u == 0 || l == 0 {
        return;
    }
    if u < l {
        diags.push(
            Diagnostic::error(
                Code::PeriodDecreasing,
                format!("{upper_name} runs faster than {lower_name} below it"),
                upper.period.span,
                format!("period {}", show(u)),
            )
            .with_label(lower.period.span, format!("{lower_name} has period {}", show(l)))
            .with_note("going up the hierarchy, layers run at the same rate or slower (the paper: 12 ms, 24 ms, 48 ms)")
            .with_help(format!("give {upper_name} a period that is a multiple of {}", show(l))),
        );
    } else if u % l != 0 {
        let lower_multiple = u / l * l;
        diags.push(
            Diagnostic::error(
                Code::PeriodNotMultiple,
                format!("the period of {upper_name} is not a multiple of {lower_name} below it"),
                upper.period.span,
                format!("period {}", show(u)),
            )
            .with_label(lower.period.span, format!("{lower_name} has period {}", show(l)))
            .with_note("a layer takes one step every f steps of the layer below, for an integer f ≥ 1")
            .with_help(format!("use {} or {}", show(lower_multiple.max(l)), show(lower_multiple + l))),
        );
    }
}

/// `12 ms`, `500 us`.
pub fn show(micros: u64) -> String {
    if micros.is_multiple_of(1000) { format!("{} ms", micros / 1000) } else { format!("{micros} us") }
}

/// Checks between parents and parts: periods, mirrors, masters and slaves.
pub fn hierarchy(env: &Env, diags: &mut Diagnostics, agents: &[Option<AgentDef>]) {
    let asts = &env.g.agents;
    for (pi, parent) in agents.iter().enumerate() {
        let Some(parent) = parent else { continue };
        let parent_ast = asts[pi];
        let parent_broken = broken_members(env, parent_ast);
        for part in &parent.parts {
            let Some(child) = &agents[part.agent.index()] else {
                continue;
            };
            let child_ast = asts[part.agent.index()];
            // Which layers meet is unknown when one failed to parse (reported).
            if ast::has(&parent_ast.broken, "layer") || ast::has(&child_ast.broken, "layer") {
                continue;
            }
            if let (Some(lowest), Some(top)) = (parent_ast.layers.first(), child_ast.layers.last()) {
                period_pair(
                    diags,
                    lowest,
                    &format!("layer `{}` of `{}`", lowest.name.name, parent.name),
                    top,
                    &format!("layer `{}` of part `{}`", top.name.name, part.name),
                );
            }
            // The child's top layer mirrors the parent's lowest layer.
            if let (Some(top_ast), Some(above)) = (child_ast.layers.last(), parent.layers.first()) {
                let part_ast = parent_ast.parts.iter().find(|p| p.name.name == part.name);
                let is_param = |name: &str| child.params.iter().any(|(n, _)| n == name);
                let binds = |a: &&ast::NamedArg| a.mirror.is_some() || !is_param(&a.name.name);
                let above_name = above.name.as_str();
                let above = Above { layer: above, agent: &parent.name, broken: &parent_ast.layers[0].broken };
                for decl in &top_ast.decls {
                    let ast::Decl::Mirror(m) = decl else { continue };
                    let nearby = [(child, child_ast), (parent, parent_ast)];
                    let arg = part_ast.and_then(|p| p.args.iter().filter(binds).find(|a| a.name.name == m.name.name));
                    match &m.actuator {
                        Some(source) => mirror(env, diags, m, source, m.layer.as_ref(), &above, &nearby),
                        None => match arg {
                            Some(arg) => match binding_path(&arg.value).as_deref() {
                                Some([source]) => mirror(env, diags, m, source, None, &above, &nearby),
                                Some([sibling, rest @ ..]) => {
                                    let (layer, actuator) = match rest {
                                        [layer, actuator] => (Some(*layer), *actuator),
                                        [actuator] => (None, *actuator),
                                        _ => continue,
                                    };
                                    let top = child.layers.last();
                                    let broken = &parent_broken;
                                    let target = SiblingTarget { part, parent, top, agents, broken };
                                    let source = SiblingSource { part: sibling, layer, actuator, span: arg.value.span };
                                    crate::check::siblings::mirror(env, diags, m, &target, &source);
                                }
                                // Reported by `check_agent` (E0209).
                                _ => {}
                            },
                            None => diags.push(
                                Diagnostic::error(
                                    Code::UnboundMirror,
                                    format!(
                                        "mirror `{}` of `{}` is not bound by part `{}`",
                                        m.name.name, child.name, part.name
                                    ),
                                    part.span,
                                    format!("no `mirror {} = ...` here", m.name.name),
                                )
                                .with_label(m.span, "this mirror has no source")
                                .with_help(format!(
                                    "bind it to an actuator of layer `{above_name}`: `part {}: {}(mirror {} = actuator_name)`",
                                    part.name, child.name, m.name.name
                                )),
                            ),
                        },
                    }
                }
            }
        }
        masters(env, diags, parent, parent_ast, agents, &parent_broken);
    }
    // Mirrors between the layers of one agent (unless a layer failed to parse: which is above
    // which is then unknown).
    for (ai, agent) in agents.iter().enumerate() {
        let Some(agent) = agent else { continue };
        let agent_ast = asts[ai];
        if ast::has(&agent_ast.broken, "layer") {
            continue;
        }
        for (i, layer_ast) in agent_ast.layers.iter().enumerate() {
            let above = agent.layers.get(i + 1);
            for decl in &layer_ast.decls {
                let ast::Decl::Mirror(m) = decl else { continue };
                match (above, &m.actuator) {
                    (Some(above), Some(source)) => {
                        let broken = &agent_ast.layers[i + 1].broken;
                        let above = Above { layer: above, agent: &agent.name, broken };
                        mirror(env, diags, m, source, m.layer.as_ref(), &above, &[(agent, agent_ast)])
                    }
                    (Some(above), None) => diags.push(
                        Diagnostic::error(
                            Code::UnboundMirror,
                            format!("mirror `{}` has no source", m.name.name),
                            m.span,
                            "no `= actuator`",
                        )
                        .with_note("only mirrors of an agent's top layer are bound by the parent's part declaration")
                        .with_help(format!(
                            "name the actuator of layer `{}` above: `mirror {}: ... = actuator_name;`",
                            above.name, m.name.name
                        )),
                    ),
                    (None, _) => {}
                }
            }
        }
    }
}

/// The layer directly above a mirror.
pub struct Above<'a> {
    pub layer: &'a LayerDef,
    /// Its agent's name.
    pub agent: &'a str,
    /// Its declarations that failed to parse.
    pub broken: &'a [ast::Broken],
}

/// Checks one mirror against the layer directly above. `nearby` lists agents whose other
/// layers are searched to explain a wrong layer.
pub fn mirror(
    env: &Env,
    diags: &mut Diagnostics,
    m: &ast::Mirror,
    source: &ast::Ident,
    layer: Option<&ast::Ident>,
    above: &Above<'_>,
    nearby: &[(&AgentDef, &ast::Agent)],
) {
    let (above_agent, above_broken, above) = (above.agent, above.broken, above.layer);
    let full = match layer {
        Some(l) => format!("{}.{}", l.name, source.name),
        None => source.name.clone(),
    };
    let elsewhere = || {
        nearby.iter().flat_map(|(a, _)| a.layers.iter().map(move |l| (*a, l))).find_map(|(a, l)| {
            if std::ptr::eq(l, above) {
                return None;
            }
            let named_right = layer.is_none_or(|n| n.name == l.name);
            let act = l.actuators.iter().find(|x| x.name == source.name)?;
            named_right.then(|| (a.name.clone(), l.name.clone(), act.span))
        })
    };
    if let Some(l) = layer
        && l.name != above.name
    {
        let mut d = Diagnostic::error(
            Code::MirrorNotAbove,
            format!("mirror `{}` reads layer `{}`, which is not directly above", m.name.name, l.name),
            l.span,
            "not the layer directly above",
        )
        .with_note(format!("the layer directly above is `{}` of `{above_agent}`", above.name))
        .with_help(
            "a layer can only mirror actuators of the layer directly above it; pass the value down through that layer",
        );
        if let Some((agent, layer, span)) = elsewhere() {
            d = d.with_label(span, format!("`{}` is an actuator of layer `{layer}` of `{agent}`", source.name));
        }
        diags.push(d);
        return;
    }
    match above.actuators.iter().find(|a| a.name == source.name) {
        Some(a) => {
            if a.ty != m_ty(env, m) && a.ty != Ty::Error && m_ty(env, m) != Ty::Error {
                let (an, mn) = (env.hir.type_name(a.ty), env.hir.type_name(m_ty(env, m)));
                diags.push(
                    Diagnostic::error(
                        Code::TypeMismatch,
                        format!("mirror `{}` is `{mn}` but actuator `{full}` is `{an}`", m.name.name),
                        m.ty.span,
                        format!("declared `{mn}`"),
                    )
                    .with_label(a.span, format!("actuator of type `{an}`"))
                    .with_help(format!("declare the mirror as `{an}`")),
                );
            }
        }
        // Its declaration failed to parse (reported).
        None if ast::declares(above_broken, &["actuator"], &source.name) => {}
        // A mirror of the layer above: the value passes through it unchanged (language.md §9.3).
        None if let Some(pass) =
            above.sensors.iter().find(|s| s.name == source.name && matches!(s.kind, SensorKind::Mirror { .. })) =>
        {
            let mty = m_ty(env, m);
            if pass.ty != mty && pass.ty != Ty::Error && mty != Ty::Error {
                let (pn, mn) = (env.hir.type_name(pass.ty), env.hir.type_name(mty));
                diags.push(
                    Diagnostic::error(
                        Code::TypeMismatch,
                        format!("mirror `{}` is `{mn}` but mirror `{full}` it passes on is `{pn}`", m.name.name),
                        m.ty.span,
                        format!("declared `{mn}`"),
                    )
                    .with_label(pass.span, format!("mirror of type `{pn}`"))
                    .with_help(format!("declare the mirror as `{pn}`")),
                );
            }
        }
        None => {
            if let Some((agent, layer, span)) = elsewhere() {
                diags.push(
                    Diagnostic::error(Code::MirrorNotAbove, format!("mirror `{}` reads actuator `{}`, which is not in the layer directly above", m.name.name, source.name), source.span, "not in the layer directly above")
                        .with_label(span, format!("`{}` is an actuator of layer `{layer}` of `{agent}`", source.name))
                        .with_note(format!("the layer directly above is `{}` of `{above_agent}`", above.name))
                        .with_help("a layer can only mirror actuators of the layer directly above it; pass the value down through that layer"),
                );
                return;
            }
            let mut d = Diagnostic::error(
                Code::UnknownActuator,
                format!("no actuator `{}` in layer `{}` of `{above_agent}` to mirror", source.name, above.name),
                source.span,
                "unknown actuator",
            );
            d = if above.sensors.iter().any(|s| s.name == source.name) {
                d.with_help(format!("`{}` is a sensor there; mirrors read actuators", source.name))
            } else {
                match suggest::help(&source.name, above.actuators.iter().map(|a| a.name.as_str())) {
                    Some(h) => d.with_help(h),
                    None => d.with_help(format!("declare `actuator {}` in layer `{}`", source.name, above.name)),
                }
            };
            diags.push(d);
        }
    }
}

fn m_ty(env: &Env, m: &ast::Mirror) -> Ty {
    env.g.ty(&m.ty, &mut Diagnostics::new())
}

/// Master/slave references among the parts of `parent`; `broken` names its parts that failed
/// (reported).
fn masters(
    env: &Env,
    diags: &mut Diagnostics,
    parent: &AgentDef,
    parent_ast: &ast::Agent,
    agents: &[Option<AgentDef>],
    broken: &std::collections::BTreeSet<String>,
) {
    let n = parent.parts.len();
    let mut adjacency = vec![Vec::new(); n];
    // The first relation found for each pair of parts: its span, its label, whether it is a mirror.
    let mut edge_span: BTreeMap<(usize, usize), (Span, String, bool)> = BTreeMap::new();
    for (ci, part) in parent.parts.iter().enumerate() {
        let Some(child) = &agents[part.agent.index()] else {
            continue;
        };
        for layer in &child.layers {
            for b in &layer.behaviors {
                let Some(m) = &b.master else { continue };
                let Some(si) = parent.parts.iter().position(|p| p.name == m.part) else {
                    if broken.contains(&m.part) {
                        continue;
                    }
                    let mut d = Diagnostic::error(
                        Code::UnknownMaster,
                        format!(
                            "slave `{}` follows `{}`, but `{}` has no part `{}`",
                            b.name, m.part, parent.name, m.part
                        ),
                        m.span,
                        "unknown sibling",
                    )
                    .with_label(part.span, format!("`{}` is a part of `{}` here", part.name, parent.name));
                    let siblings: Vec<&str> =
                        parent.parts.iter().filter(|p| p.name != part.name).map(|p| p.name.as_str()).collect();
                    d = match suggest::help(&m.part, siblings.iter().copied()) {
                        Some(h) => d.with_help(h),
                        None => d.with_help(format!("masters are behaviors of sibling parts: {}", siblings.join(", "))),
                    };
                    diags.push(d);
                    continue;
                };
                let Some(sibling) = &agents[parent.parts[si].agent.index()] else {
                    continue;
                };
                let found: Vec<&LayerDef> = sibling
                    .layers
                    .iter()
                    .filter(|l| m.layer.as_ref().is_none_or(|n| *n == l.name))
                    .filter(|l| l.behaviors.iter().any(|x| x.name == m.behavior))
                    .collect();
                let sibling_ast = env.g.agents[parent.parts[si].agent.index()];
                let declared_broken =
                    sibling_ast.layers.iter().any(|l| ast::declares(&l.broken, &["behavior"], &m.behavior));
                match found.as_slice() {
                    // Its declaration failed to parse (reported).
                    [] if declared_broken => {}
                    [] => {
                        let all: Vec<&str> =
                            sibling.layers.iter().flat_map(|l| l.behaviors.iter().map(|b| b.name.as_str())).collect();
                        let mut d = Diagnostic::error(
                            Code::UnknownMaster,
                            format!("part `{}` has no behavior `{}` to follow", m.part, m.behavior),
                            m.span,
                            "unknown master",
                        );
                        if let Some(h) = suggest::help(&m.behavior, all) {
                            d = d.with_help(h);
                        }
                        diags.push(d);
                    }
                    [master_layer] => {
                        if master_layer.period_us != layer.period_us {
                            let master_def = master_layer.behaviors.iter().find(|x| x.name == m.behavior);
                            let mut d = Diagnostic::error(
                                Code::MasterPeriodMismatch,
                                format!(
                                    "slave `{}` runs every {} but its master `{}.{}` every {}",
                                    b.name,
                                    show(layer.period_us),
                                    m.part,
                                    m.behavior,
                                    show(master_layer.period_us)
                                ),
                                m.span,
                                "periods differ",
                            );
                            if let Some(md) = master_def {
                                d = d.with_label(
                                    md.span,
                                    format!(
                                        "master in layer `{}` ({})",
                                        master_layer.name,
                                        show(master_layer.period_us)
                                    ),
                                );
                            }
                            d = d.with_note("a slave uses its master's activation of the same tick, so both layers must step together").with_help("put master and slave in layers of the same period");
                            diags.push(d);
                        }
                        if !adjacency[si].contains(&ci) {
                            adjacency[si].push(ci);
                            let label = format!("`{}` follows `{}`", part.name, parent.parts[si].name);
                            edge_span.insert((si, ci), (m.span, label, false));
                        }
                    }
                    _ => {
                        diags.push(
                            Diagnostic::error(
                                Code::UnknownMaster,
                                format!("part `{}` has a behavior `{}` in several layers", m.part, m.behavior),
                                m.span,
                                "ambiguous master",
                            )
                            .with_help(format!(
                                "name the layer: `follows {}.{}.{}`",
                                m.part, found[0].name, m.behavior
                            )),
                        );
                    }
                }
            }
        }
    }
    // Sibling mirror bindings: the mirrored part acts before the mirroring one.
    for e in crate::check::siblings::edges(parent) {
        if !adjacency[e.from].contains(&e.to) {
            adjacency[e.from].push(e.to);
            edge_span.insert((e.from, e.to), (e.span, e.label, true));
        }
    }
    for component in strongly_connected(&adjacency) {
        let start = component[0];
        if component.len() == 1 && !adjacency[start].contains(&start) {
            continue;
        }
        let cycle = shortest_cycle(&adjacency, &component, start);
        let part = |i: usize| parent.parts[i].name.as_str();
        let path = cycle.iter().map(|&i| part(i)).collect::<Vec<_>>().join(" → ");
        let edges: Vec<&(Span, String, bool)> = cycle.windows(2).filter_map(|w| edge_span.get(&(w[0], w[1]))).collect();
        let Some(((sp0, label0, _), rest)) = edges.split_first().map(|(f, r)| (*f, r)) else {
            continue;
        };
        let mirrors = edges.iter().any(|(_, _, is_mirror)| *is_mirror);
        let (message, order, help) = if mirrors {
            (
                format!("masters, slaves and sibling mirrors of the parts of `{}` form a cycle", parent.name),
                "acts first → acts next",
                "a part acts after the masters it follows and the siblings it mirrors, in the same tick, \
                 so these relations must be acyclic",
            )
        } else {
            (
                format!("masters and slaves of the parts of `{}` form a cycle", parent.name),
                "master → slave",
                "masters run before their slaves in the same tick, so the relation must be acyclic",
            )
        };
        let mut d = Diagnostic::error(Code::MasterSlaveCycle, message, *sp0, label0.clone());
        for (sp, label, _) in rest {
            d = d.with_label(*sp, label.clone());
        }
        d = d
            .with_note(format!("cycle ({order}): {path}"))
            .with_note(format!("in agent `{}`", parent_ast.name.name))
            .with_help(help);
        diags.push(d);
    }
}
