//! Programs: one robot configuration each, checked over its whole instance tree.
//!
//! Guarantees: every program has a root agent and a base period; every layer reachable from
//! the root has a period that is a multiple of the base period; with agent parameters
//! evaluated per instance, every physical sensor (a port, or one element of a port array) is
//! connected to exactly one layer instance and every physical actuator is bound at most once,
//! with indices in range; the root's top layer mirrors nothing and follows no master.

use std::collections::{BTreeMap, BTreeSet};

use crate::check::Env;
use crate::check::agents::{named_args, show};
use crate::check::consts::{self, Value};
use crate::check::layer::LayerCx;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;
use crate::resolve::Global;
use crate::span::Span;
use crate::suggest;

/// The default base period: the paper's 12 ms servo cycle.
pub const DEFAULT_BASE_PERIOD_US: u64 = 12_000;
/// More instances than this is a mistake (or an attack), not a robot.
pub const MAX_INSTANCES: usize = 100_000;

/// Checks every program; `in_cycle` marks the agents that contain themselves (E0210, reported
/// by `agents::order`), whose instance trees would be infinite and are not walked.
pub fn check(env: &Env, diags: &mut Diagnostics, agents: &[Option<AgentDef>], in_cycle: &[bool]) -> Vec<ProgramDef> {
    let mut out = Vec::new();
    for program in &env.g.programs {
        let base = program.period.map_or(DEFAULT_BASE_PERIOD_US, |p| p.micros);
        let Some(root) = &program.root else {
            // A `root` that failed to parse was reported.
            if ast::has(&program.broken, "root") {
                continue;
            }
            diags.push(
                Diagnostic::error(
                    Code::NoProgram,
                    format!("program `{}` has no root agent", program.name.name),
                    program.name.span,
                    "no `root`",
                )
                .with_help("add `root NAME: Agent;` naming the top agent of the robot"),
            );
            continue;
        };
        let Some(Global::Agent(agent)) = env.g.lookup(&root.agent.name) else {
            if env.g.is_broken(&root.agent.name) {
                continue;
            }
            let mut d = Diagnostic::error(
                Code::UnknownAgent,
                format!("unknown agent `{}`", root.agent.name),
                root.agent.span,
                "not an agent",
            );
            if let Some(h) = suggest::help(&root.agent.name, env.g.names_of(|g| matches!(g, Global::Agent(_)))) {
                d = d.with_help(h);
            }
            diags.push(d);
            continue;
        };
        let Some(def) = &agents[agent.index()] else {
            continue;
        };
        let mut cx = LayerCx::constant(env, diags, &[], "an agent argument");
        let args = named_args(&mut cx, &def.name, &def.params, &root.args, root.span, "an agent argument");
        let root_part = PartDef { name: root.name.name.clone(), agent, args, bindings: Vec::new(), span: root.span };
        root_rules(env, diags, def, agent);
        if !reaches_cycle(agents, agent, in_cycle) {
            instances(env, diags, agents, &root_part, base, program);
        }
        out.push(ProgramDef {
            name: program.name.name.clone(),
            base_period_us: base,
            root: root_part,
            span: program.span,
        });
    }
    out
}

/// Whether the instance tree of `root` contains an agent of a part cycle.
fn reaches_cycle(agents: &[Option<AgentDef>], root: AgentId, in_cycle: &[bool]) -> bool {
    let mut seen = vec![false; agents.len()];
    let mut stack = vec![root.index()];
    while let Some(a) = stack.pop() {
        if std::mem::replace(&mut seen[a], true) {
            continue;
        }
        if in_cycle.get(a).copied().unwrap_or(false) {
            return true;
        }
        if let Some(def) = &agents[a] {
            stack.extend(def.parts.iter().map(|p| p.agent.index()));
        }
    }
    false
}

/// Nothing is above the root agent's top layer and it has no siblings.
fn root_rules(env: &Env, diags: &mut Diagnostics, def: &AgentDef, agent: AgentId) {
    let ast = env.g.agents[agent.index()];
    let Some(top) = ast.layers.last() else { return };
    for decl in &top.decls {
        if let ast::Decl::Mirror(m) = decl {
            diags.push(
                Diagnostic::error(
                    Code::MirrorNotAbove,
                    format!("mirror `{}` in the top layer of the root agent `{}`", m.name.name, def.name),
                    m.span,
                    "there is no layer above",
                )
                .with_help(
                    "the root agent's top layer is the top of the robot; use an `input` for values from outside",
                ),
            );
        }
    }
    for layer in &def.layers {
        for b in &layer.behaviors {
            if let Some(m) = &b.master {
                diags.push(
                    Diagnostic::error(
                        Code::UnknownMaster,
                        format!("slave `{}` of the root agent `{}` has no siblings to follow", b.name, def.name),
                        m.span,
                        "no sibling `".to_string() + &m.part + "`",
                    )
                    .with_help("masters are behaviors of sibling parts; the root agent has none"),
                );
            }
        }
    }
}

struct Binding {
    span: Span,
    path: String,
    /// The `part` (or `root`) declaration of the instance.
    part: Span,
}

fn instances(
    env: &Env,
    diags: &mut Diagnostics,
    agents: &[Option<AgentDef>],
    root: &PartDef,
    base: u64,
    program: &ast::Program,
) {
    let root_values: Vec<Value> =
        root.args.iter().map(|a| consts::eval(a, env, Some(&[])).unwrap_or(Value::Int(0))).collect();
    let mut stack = vec![(root.agent, root_values, root.name.clone(), root.span)];
    let mut inputs: BTreeMap<(PortId, i64), Binding> = BTreeMap::new();
    let mut outputs: BTreeMap<(PortId, i64), Binding> = BTreeMap::new();
    let mut reported: BTreeSet<(Span, Code)> = BTreeSet::new();
    let mut count = 0usize;
    while let Some((agent, values, path, part_span)) = stack.pop() {
        count += 1;
        if count > MAX_INSTANCES {
            diags.push(
                Diagnostic::error(
                    Code::TooManyInstances,
                    format!("program `{}` has more than {MAX_INSTANCES} agent instances", program.name.name),
                    program.name.span,
                    "too many instances",
                )
                .with_help("check the parts of the agents; a robot has tens of agents, not thousands"),
            );
            return;
        }
        let Some(def) = &agents[agent.index()] else {
            continue;
        };
        // An invalid base period was reported; the default would only be guessed.
        let base_known = !ast::has(&program.broken, "period");
        for layer in &def.layers {
            if base_known && layer.period_us % base != 0 && reported.insert((layer.span, Code::PeriodNotBase)) {
                let ast_layer = env.g.agents[agent.index()].layers.iter().find(|l| l.name.name == layer.name);
                let span = ast_layer.map_or(layer.span, |l| l.period.span);
                diags.push(
                    Diagnostic::error(
                        Code::PeriodNotBase,
                        format!("period of layer `{}` is not a multiple of the base period {}", layer.name, show(base)),
                        span,
                        format!("{} is not a multiple of {}", show(layer.period_us), show(base)),
                    )
                    .with_label(
                        program.period.map_or(program.name.span, |p| p.span),
                        format!("base period of program `{}`", program.name.name),
                    )
                    .with_help(format!("use a multiple of {}", show(base))),
                );
            }
            // Gains that depend on parameters are only known per instance.
            let taus = layer.actuators.iter().filter_map(|a| match &a.kind {
                ActuatorKind::Continuous { tau } => Some(tau),
                ActuatorKind::Discrete { .. } => None,
            });
            let target_taus = layer.behaviors.iter().flat_map(|b| b.targets.iter().filter_map(|t| t.tau.as_ref()));
            for tau in taus.chain(target_taus) {
                if consts::eval(tau, env, None).is_some() {
                    continue; // constant: checked where it is written
                }
                if let Some(v) = consts::eval(tau, env, Some(&values)).and_then(|v| v.as_real())
                    && !(v > 0.0 && v <= 1.0)
                    && reported.insert((tau.span, Code::TauOutOfRange))
                {
                    diags.push(
                        Diagnostic::error(
                            Code::TauOutOfRange,
                            format!("gain `tau` is {v} in instance `{path}`, outside (0, 1]"),
                            tau.span,
                            "out of range for this instance",
                        )
                        .with_label(part_span, "the instance's arguments")
                        .with_help("pass a gain above 0 and at most 1"),
                    );
                }
            }
            // Constants that read parameters can only be computed per instance.
            let mut constants: Vec<(&TExpr, String)> = Vec::new();
            for a in &layer.actuators {
                constants.push((&a.default, format!("the default of actuator `{}`", a.name)));
                if let ActuatorKind::Continuous { tau } = &a.kind {
                    constants.push((tau, format!("the gain `tau` of actuator `{}`", a.name)));
                }
                if let Some((_, Some(index))) = &a.output {
                    constants.push((index, format!("the port index of actuator `{}`", a.name)));
                }
            }
            for b in &layer.behaviors {
                for t in b.targets.iter().filter_map(|t| t.tau.as_ref()) {
                    constants.push((t, format!("a gain `tau` of behavior `{}`", b.name)));
                }
            }
            for sensor in &layer.sensors {
                if let Some(init) = &sensor.init {
                    constants.push((init, format!("the initial value of sensor `{}`", sensor.name)));
                }
                if let SensorKind::Input { index: Some(index), .. } = &sensor.kind {
                    constants.push((index, format!("the port index of sensor `{}`", sensor.name)));
                }
            }
            for c in &layer.components {
                for a in &c.args {
                    constants.push((a, format!("an argument of component `{}`", c.name)));
                }
            }
            for (e, what) in constants {
                instance_constant(env, diags, &mut reported, e, &values, &what, &path, part_span);
            }
            for sensor in &layer.sensors {
                if let SensorKind::Input { port, index } = &sensor.kind {
                    let at = Binding {
                        span: sensor.span,
                        path: format!("{path}.{}.{}", layer.name, sensor.name),
                        part: part_span,
                    };
                    bind(env, diags, &mut inputs, &mut reported, *port, index.as_ref(), &values, at, true);
                }
            }
            for actuator in &layer.actuators {
                if let Some((port, index)) = &actuator.output {
                    let at = Binding {
                        span: actuator.span,
                        path: format!("{path}.{}.{}", layer.name, actuator.name),
                        part: part_span,
                    };
                    bind(env, diags, &mut outputs, &mut reported, *port, index.as_ref(), &values, at, false);
                }
            }
        }
        for part in def.parts.iter().rev() {
            let child = agents.get(part.agent.index()).and_then(Option::as_ref);
            let names = child.map_or(&[][..], |c| &c.params[..]).iter().map(|(n, _)| n);
            for (a, name) in part.args.iter().zip(names) {
                let what = format!("argument `{name}` of part `{}`", part.name);
                instance_constant(env, diags, &mut reported, a, &values, &what, &path, part_span);
            }
            let child_values: Vec<Value> =
                part.args.iter().map(|a| consts::eval(a, env, Some(&values)).unwrap_or(Value::Int(0))).collect();
            stack.push((part.agent, child_values, format!("{path}.{}", part.name), part.span));
        }
    }
}

/// Reports `what`, a constant expression of instance `path` that reads the instance's
/// parameters, if it cannot be computed with their values `values` (E0307, once per
/// expression); a constant that needs no parameters was reported where it is written.
#[allow(clippy::too_many_arguments)]
fn instance_constant(
    env: &Env,
    diags: &mut Diagnostics,
    reported: &mut BTreeSet<(Span, Code)>,
    e: &TExpr,
    values: &[Value],
    what: &str,
    path: &str,
    part_span: Span,
) {
    let Err(why) = consts::fold(e, env.const_values, Some(values)) else { return };
    if consts::fold(e, env.const_values, None) != Err(consts::NoValue::Unknown) {
        return;
    }
    if let Some(d) = consts::no_value_diagnostic(why, &format!("{what} in instance `{path}`"))
        && reported.insert((e.span, Code::NotConstant))
    {
        diags.push(d.with_label(part_span, "with the arguments of this instance"));
    }
}

#[allow(clippy::too_many_arguments)]
fn bind(
    env: &Env,
    diags: &mut Diagnostics,
    map: &mut BTreeMap<(PortId, i64), Binding>,
    reported: &mut BTreeSet<(Span, Code)>,
    port: PortId,
    index: Option<&TExpr>,
    values: &[Value],
    at_binding: Binding,
    input: bool,
) {
    let (span, path) = (at_binding.span, at_binding.path.as_str());
    let Some(def) = env.hir.ports.get(port.index()) else {
        return;
    };
    let at = match index {
        None => 0,
        Some(e) => match consts::eval(e, env, Some(values)) {
            Some(Value::Int(v)) => {
                let size = def.size.unwrap_or(0) as i64;
                if !(0..size).contains(&v) {
                    // A constant index was reported where it is written.
                    let constant = consts::eval(e, env, None).is_some();
                    if !constant && reported.insert((e.span, Code::BadIndex)) {
                        diags.push(
                            Diagnostic::error(
                                Code::BadIndex,
                                format!("index {v} is out of range for port `{}` of {size}", def.name),
                                e.span,
                                format!("is {v} in instance `{path}`"),
                            )
                            .with_label(def.span, "declared here")
                            .with_help(format!("valid indices are 0 to {}", size - 1)),
                        );
                    }
                    return;
                }
                v
            }
            _ => return,
        },
    };
    let key = (port, at);
    match map.get(&key) {
        Some(first) => {
            let code = if input { Code::SensorConnectedTwice } else { Code::OutputBoundTwice };
            if !reported.insert((at_binding.part, code)) {
                return;
            }
            let element = if def.size.is_some() { format!("`{}[{at}]`", def.name) } else { format!("`{}`", def.name) };
            let (message, help) = if input {
                (
                    format!("physical sensor {element} is connected to more than one layer"),
                    "connect each physical sensor to one layer; other layers get it through aggregates and mirrors",
                )
            } else {
                (
                    format!("physical actuator {element} is driven by more than one actuator"),
                    "bind each physical actuator once",
                )
            };
            let d = if first.span == span {
                // Two instances of one definition: the parts' arguments are what differ.
                Diagnostic::error(code, message, at_binding.part, format!("`{path}` connects it again"))
                    .with_label(first.part, format!("`{}` connects it first", first.path))
                    .with_label(span, "through this declaration")
            } else {
                Diagnostic::error(code, message, span, format!("connected again in `{path}`"))
                    .with_label(first.span, format!("first connected in `{}`", first.path))
            };
            diags.push(d.with_help(help));
        }
        None => {
            map.insert(key, at_binding);
        }
    }
}
