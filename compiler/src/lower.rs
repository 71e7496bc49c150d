//! Lowering: a checked program ([`Hir`] + [`ProgramDef`]) → the instance-level [`Ir`].
//!
//! Guarantees: the result satisfies [`Ir::validate`] whenever the check reported no error (this
//! pass trusts the checks and returns `Err` with an explanation instead of panicking if they
//! were skipped); agent parameters are evaluated per instance; sibling agents are ordered so
//! that masters act before their slaves and a sibling whose actuator is mirrored before the
//! parts that mirror it (declaration order otherwise).

use crate::check::consts::{Value, eval_with};
use crate::hir::*;
use crate::ir::*;

/// Lowers program `program` of `hir`.
pub fn lower(hir: &Hir, program: &ProgramDef) -> Result<Ir, String> {
    let mut ir = Ir {
        program: program.name.clone(),
        base_period_us: program.base_period_us.max(1),
        root: InstanceId(0),
        instances: Vec::new(),
        layers: Vec::new(),
        sense_order: Vec::new(),
        act_order: Vec::new(),
        aggregates: Vec::new(),
        mirrors: Vec::new(),
        masters: Vec::new(),
        inputs: Vec::new(),
        outputs: Vec::new(),
    };
    let root_values = args(hir, &program.root.args, &[])?;
    instantiate(hir, &mut ir, program.root.agent, root_values, program.root.name.clone(), None)?;
    let root = ir.root;
    sense_order(&mut ir, root);
    act_order(hir, &mut ir, root)?;
    let mut passes = Vec::new();
    for layer in 0..ir.layers.len() {
        links(hir, &mut ir, LayerInstId(layer as u32), &mut passes)?;
    }
    resolve_passes(&mut ir, passes)?;
    if cfg!(debug_assertions) {
        ir.validate(hir)?;
    }
    Ok(ir)
}

fn args(hir: &Hir, args: &[TExpr], values: &[Value]) -> Result<Vec<Value>, String> {
    args.iter()
        .map(|a| {
            eval_with(a, &hir.const_values, Some(values))
                .ok_or_else(|| "an agent argument could not be evaluated".to_string())
        })
        .collect()
}

fn instantiate(
    hir: &Hir,
    ir: &mut Ir,
    agent: AgentId,
    params: Vec<Value>,
    path: String,
    parent: Option<InstanceId>,
) -> Result<InstanceId, String> {
    if ir.instances.len() > crate::check::programs::MAX_INSTANCES {
        return Err("too many instances".into());
    }
    let def = hir.agents.get(agent.index()).ok_or("unknown agent")?;
    let id = InstanceId(ir.instances.len() as u32);
    ir.instances.push(Instance {
        agent,
        path: path.clone(),
        params: params.clone(),
        parent,
        children: Vec::new(),
        layers: Vec::new(),
    });
    for (i, layer) in def.layers.iter().enumerate() {
        let lid = LayerInstId(ir.layers.len() as u32);
        let period_ticks = layer.period_us / ir.base_period_us;
        if period_ticks == 0 || layer.period_us % ir.base_period_us != 0 {
            return Err(format!("layer `{}` is not a multiple of the base period", layer.name));
        }
        ir.layers.push(LayerInst {
            instance: id,
            layer: i as u32,
            path: format!("{}/{}", path.replace('.', "/"), layer.name),
            period_ticks,
        });
        ir.instances[id.index()].layers.push(lid);
    }
    for part in &def.parts {
        let values = args(hir, &part.args, &params)?;
        let child = instantiate(hir, ir, part.agent, values, format!("{path}.{}", part.name), Some(id))?;
        ir.instances[id.index()].children.push(child);
    }
    Ok(id)
}

/// Children before parents, and inside an agent bottom to top.
fn sense_order(ir: &mut Ir, root: InstanceId) {
    let mut stack = vec![(root, false)];
    while let Some((id, expanded)) = stack.pop() {
        if expanded {
            let layers = ir.instances[id.index()].layers.clone();
            ir.sense_order.extend(layers);
        } else {
            stack.push((id, true));
            for &c in ir.instances[id.index()].children.iter().rev() {
                stack.push((c, false));
            }
        }
    }
}

/// Parents before children, inside an agent top to bottom, masters' agents before slaves' and
/// mirrored siblings before the siblings that mirror them.
fn act_order(hir: &Hir, ir: &mut Ir, root: InstanceId) -> Result<(), String> {
    let mut stack = vec![root];
    while let Some(id) = stack.pop() {
        let inst = &ir.instances[id.index()];
        ir.act_order.extend(inst.layers.iter().rev().copied());
        let children = inst.children.clone();
        let def = &hir.agents[inst.agent.index()];
        // Sibling edges master → slave and mirrored → mirroring, by part name.
        let n = children.len();
        let mut before = vec![Vec::new(); n];
        for (ci, part) in def.parts.iter().enumerate().take(n) {
            for (_, source) in &part.bindings {
                if let BindingSource::Sibling { part: sibling, .. } = source
                    && let Some(si) = def.parts.iter().position(|p| p.name == *sibling)
                    && si != ci
                    && !before[ci].contains(&si)
                {
                    before[ci].push(si);
                }
            }
        }
        for (ci, &child) in children.iter().enumerate() {
            let child_def = &hir.agents[ir.instances[child.index()].agent.index()];
            for layer in &child_def.layers {
                for b in &layer.behaviors {
                    if let Some(m) = &b.master
                        && let Some(mi) = def.parts.iter().position(|p| p.name == m.part)
                        && mi != ci
                        && !before[ci].contains(&mi)
                    {
                        before[ci].push(mi);
                    }
                }
            }
        }
        // Kahn's algorithm, smallest part index first, so the order is deterministic.
        let mut placed = vec![false; n];
        let mut ordered = Vec::with_capacity(n);
        while ordered.len() < n {
            let Some(next) = (0..n).find(|&i| !placed[i] && before[i].iter().all(|&b| placed[b])) else {
                return Err(format!("master/slave or sibling mirror cycle among the parts of `{}`", def.name));
            };
            placed[next] = true;
            ordered.push(children[next]);
        }
        for &c in ordered.iter().rev() {
            stack.push(c);
        }
    }
    Ok(())
}

/// A mirror bound to a mirror of the layer above: (layer, its mirror, the layer above, the
/// mirror there it passes on).
type Pass = (LayerInstId, SensorId, LayerInstId, SensorId);

/// Links each mirror of a mirror to the actuator at the end of its chain. Exact: whenever the
/// actuator changes (its layer is due), every layer between is due too (periods are multiples
/// going up, siblings share a period) and acts before the layer that reads the value, so the
/// mirror in the middle always holds the actuator's newest value when it is passed on.
fn resolve_passes(ir: &mut Ir, mut passes: Vec<Pass>) -> Result<(), String> {
    while !passes.is_empty() {
        let before = passes.len();
        passes.retain(|&(to, sensor, via, via_sensor)| {
            let Some(source) = ir.mirrors.iter().find(|m| m.to == via && m.sensor == via_sensor).copied() else {
                return true;
            };
            ir.mirrors.push(MirrorLink { from: source.from, actuator: source.actuator, to, sensor });
            false
        });
        if passes.len() == before {
            return Err("a mirror passed on from a mirror without a source".into());
        }
    }
    Ok(())
}

fn links(hir: &Hir, ir: &mut Ir, lid: LayerInstId, passes: &mut Vec<Pass>) -> Result<(), String> {
    let l = ir.layers[lid.index()].clone();
    let inst = ir.instances[l.instance.index()].clone();
    let agent = &hir.agents[inst.agent.index()];
    let def = &agent.layers[l.layer as usize];
    for (si, state) in def.states.iter().enumerate() {
        let StateSlot::Aggregate { source, .. } = state else { continue };
        let (from, sensor) = match source {
            LowerSource::Part { part, sensor } => {
                let child = *inst.children.get(part.index()).ok_or("aggregate of a missing part")?;
                (*ir.instances[child.index()].layers.last().ok_or("aggregate of an agent without layers")?, *sensor)
            }
            LowerSource::Layer { layer, sensor } => {
                (*inst.layers.get(*layer as usize).ok_or("aggregate of a missing layer")?, *sensor)
            }
        };
        ir.aggregates.push(AggregateLink { from, sensor, to: lid, state: StateId(si as u32) });
    }
    let is_top = l.layer as usize + 1 == agent.layers.len();
    for (si, sensor) in def.sensors.iter().enumerate() {
        match &sensor.kind {
            SensorKind::Mirror { actuator } => {
                let (above, name) = if !is_top {
                    (inst.layers[l.layer as usize + 1], actuator.clone().ok_or("unbound mirror below the top layer")?)
                } else {
                    let parent = inst.parent.ok_or_else(|| format!("mirror `{}` in the root agent", sensor.name))?;
                    let p = &ir.instances[parent.index()];
                    let part_index = p.children.iter().position(|&c| c == l.instance).ok_or("orphan instance")?;
                    let pdef = &hir.agents[p.agent.index()];
                    let part = &pdef.parts[part_index];
                    let lowest = *p.layers.first().ok_or("parent without layers")?;
                    match actuator {
                        Some(a) => (lowest, a.clone()),
                        None => match part.bindings.iter().find(|(m, _)| *m == sensor.name).map(|(_, b)| b) {
                            Some(BindingSource::Parent(a)) => (lowest, a.clone()),
                            Some(BindingSource::Sibling { part, layer, actuator, .. }) => {
                                let si = pdef.parts.iter().position(|x| x.name == *part).ok_or("unknown sibling")?;
                                let sibling = &ir.instances[p.children[si].index()];
                                let sdef = &hir.agents[sibling.agent.index()];
                                let li = match layer {
                                    Some(n) => sdef.layers.iter().position(|x| x.name == *n),
                                    None => sdef.layers.len().checked_sub(1),
                                };
                                let li = li.ok_or("unknown sibling layer")?;
                                (sibling.layers[li], actuator.clone())
                            }
                            None => return Err("unbound mirror".into()),
                        },
                    }
                };
                let above_def = ir.layer_def(hir, above);
                let Some(actuator) = above_def.actuators.iter().position(|a| a.name == name) else {
                    // A mirror of a mirror: resolved to its source once every link is known.
                    let pass = above_def
                        .sensors
                        .iter()
                        .position(|s| s.name == name && matches!(s.kind, SensorKind::Mirror { .. }))
                        .ok_or_else(|| format!("no actuator `{name}` to mirror"))?;
                    passes.push((lid, SensorId(si as u32), above, SensorId(pass as u32)));
                    continue;
                };
                ir.mirrors.push(MirrorLink {
                    from: above,
                    actuator: ActuatorId(actuator as u32),
                    to: lid,
                    sensor: SensorId(si as u32),
                });
            }
            SensorKind::Input { port, index } => {
                let index = bind_index(hir, index.as_ref(), &inst.params)?;
                ir.inputs.push(Binding { layer: lid, item: si as u32, port: *port, index });
            }
            SensorKind::Derived { .. } => {}
        }
    }
    for (ai, actuator) in def.actuators.iter().enumerate() {
        if let Some((port, index)) = &actuator.output {
            let index = bind_index(hir, index.as_ref(), &inst.params)?;
            ir.outputs.push(Binding { layer: lid, item: ai as u32, port: *port, index });
        }
    }
    for (bi, b) in def.behaviors.iter().enumerate() {
        let Some(m) = &b.master else { continue };
        let parent = inst.parent.ok_or("slave in the root agent")?;
        let p = &ir.instances[parent.index()];
        let pdef = &hir.agents[p.agent.index()];
        let sibling_index = pdef.parts.iter().position(|x| x.name == m.part).ok_or("unknown master part")?;
        let sibling = &ir.instances[p.children[sibling_index].index()];
        let sdef = &hir.agents[sibling.agent.index()];
        let mut found = None;
        for (li, layer) in sdef.layers.iter().enumerate() {
            if m.layer.as_ref().is_some_and(|n| *n != layer.name) {
                continue;
            }
            if let Some(mb) = layer.behaviors.iter().position(|x| x.name == m.behavior) {
                found = Some((sibling.layers[li], mb));
            }
        }
        let (master, mb) = found.ok_or("unknown master behavior")?;
        ir.masters.push(MasterLink {
            master,
            master_behavior: BehaviorId(mb as u32),
            slave: lid,
            slave_behavior: BehaviorId(bi as u32),
        });
    }
    Ok(())
}

fn bind_index(hir: &Hir, index: Option<&TExpr>, params: &[Value]) -> Result<Option<u32>, String> {
    match index {
        None => Ok(None),
        Some(e) => match eval_with(e, &hir.const_values, Some(params)) {
            Some(Value::Int(v)) if (0..=u32::MAX as i64).contains(&v) => Ok(Some(v as u32)),
            _ => Err("a port index could not be evaluated".into()),
        },
    }
}
