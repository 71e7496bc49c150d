//! The instance-level IR of one program: every agent instance and layer instance of the robot in
//! flat arenas, with the static schedule and the links between layers.
//!
//! Guarantees to codegen (built by `lower.rs` from a [`Hir`] without errors): ids index the
//! arenas; `sense_order` lists every layer instance children before parents and, inside an
//! agent, bottom to top; `act_order` is its reverse except that among siblings a master's agent
//! comes before its slaves' agents and a mirrored sibling before the siblings mirroring it; each link connects layer instances that step together as
//! `semantics.md` requires (aggregates from the layer directly below, mirrors from the layer
//! directly above or, into a top layer, from a sibling's layer of the same period, masters in a
//! sibling layer of the same period); physical bindings have their
//! array index evaluated per instance and in range. [`Ir::validate`] re-checks these in debug
//! builds.

use crate::check::consts::Value;
use crate::hir::{ActuatorId, AgentId, BehaviorId, Hir, PortId, SensorId, StateId};

crate::hir::ids!(InstanceId, LayerInstId);

#[derive(Clone, Debug)]
pub struct Instance {
    pub agent: AgentId,
    /// `team.player.left_leg`
    pub path: String,
    pub params: Vec<Value>,
    pub parent: Option<InstanceId>,
    /// Child instances, in part order.
    pub children: Vec<InstanceId>,
    /// This instance's layers, bottom to top.
    pub layers: Vec<LayerInstId>,
}

#[derive(Clone, Debug)]
pub struct LayerInst {
    pub instance: InstanceId,
    /// Index of the layer in its agent definition.
    pub layer: u32,
    /// `team/player/soccer`
    pub path: String,
    /// Period in base ticks: due when `tick % period_ticks == 0`.
    pub period_ticks: u64,
}

/// A child sensor fed into a parent's aggregate accumulator after every step of the child.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AggregateLink {
    pub from: LayerInstId,
    pub sensor: SensorId,
    pub to: LayerInstId,
    pub state: StateId,
}

/// An actuator of the layer above (or of a sibling's layer of the same period) sampled into a
/// mirror sensor before each step of the mirroring layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MirrorLink {
    pub from: LayerInstId,
    pub actuator: ActuatorId,
    pub to: LayerInstId,
    pub sensor: SensorId,
}

/// A master's final activation copied into a slave before the slave's layer acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MasterLink {
    pub master: LayerInstId,
    pub master_behavior: BehaviorId,
    pub slave: LayerInstId,
    pub slave_behavior: BehaviorId,
}

/// A physical sensor or actuator bound to a port (element `index` of an array port).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Binding {
    pub layer: LayerInstId,
    /// A sensor for inputs, an actuator for outputs.
    pub item: u32,
    pub port: PortId,
    pub index: Option<u32>,
}

#[derive(Clone, Debug)]
pub struct Ir {
    pub program: String,
    pub base_period_us: u64,
    pub root: InstanceId,
    pub instances: Vec<Instance>,
    pub layers: Vec<LayerInst>,
    pub sense_order: Vec<LayerInstId>,
    pub act_order: Vec<LayerInstId>,
    pub aggregates: Vec<AggregateLink>,
    pub mirrors: Vec<MirrorLink>,
    pub masters: Vec<MasterLink>,
    pub inputs: Vec<Binding>,
    pub outputs: Vec<Binding>,
}

impl Ir {
    pub fn layer_def<'h>(&self, hir: &'h Hir, id: LayerInstId) -> &'h crate::hir::LayerDef {
        let l = &self.layers[id.index()];
        &hir.agents[self.instances[l.instance.index()].agent.index()].layers[l.layer as usize]
    }

    /// Re-checks the guarantees of this module; `Err` names the first broken one.
    pub fn validate(&self, hir: &Hir) -> Result<(), String> {
        let n = self.layers.len();
        let position = |order: &[LayerInstId]| {
            let mut at = vec![usize::MAX; n];
            for (i, l) in order.iter().enumerate() {
                at[l.index()] = i;
            }
            at
        };
        if self.sense_order.len() != n || self.act_order.len() != n {
            return Err("schedules must list every layer instance once".into());
        }
        let sense = position(&self.sense_order);
        let act = position(&self.act_order);
        if sense.contains(&usize::MAX) || act.contains(&usize::MAX) {
            return Err("a layer instance is missing from a schedule".into());
        }
        for a in &self.aggregates {
            if sense[a.from.index()] >= sense[a.to.index()] {
                return Err(format!(
                    "aggregate source {} is not sensed before {}",
                    self.layers[a.from.index()].path,
                    self.layers[a.to.index()].path
                ));
            }
        }
        for m in &self.mirrors {
            let (from, to) = (&self.layers[m.from.index()], &self.layers[m.to.index()]);
            if act[m.from.index()] >= act[m.to.index()] {
                return Err(format!("mirror source {} does not act before {}", from.path, to.path));
            }
            let (fi, ti) = (&self.instances[from.instance.index()], &self.instances[to.instance.index()]);
            let above = if from.instance == to.instance {
                from.layer == to.layer + 1
            } else {
                ti.parent == Some(from.instance) && from.layer == 0 && to.layer as usize + 1 == ti.layers.len()
            };
            let sibling = from.instance != to.instance
                && fi.parent.is_some()
                && fi.parent == ti.parent
                && to.layer as usize + 1 == ti.layers.len()
                && from.period_ticks == to.period_ticks;
            // A mirror passed on through mirrors between: from a layer higher up (an ancestor's, or
            // a sibling's of an ancestor) whose period is a multiple of the reader's.
            let mut ancestor = Some(to.instance);
            let mut passed = false;
            while let Some(a) = ancestor {
                let ai = &self.instances[a.index()];
                passed |= a == from.instance || (fi.parent.is_some() && fi.parent == ai.parent);
                ancestor = ai.parent;
            }
            let passed = passed && from.period_ticks % to.period_ticks.max(1) == 0;
            if !above && !sibling && !passed {
                return Err(format!(
                    "mirror source {} is neither the layer above {} nor a sibling's layer of the same period",
                    from.path, to.path
                ));
            }
        }
        for m in &self.masters {
            if act[m.master.index()] >= act[m.slave.index()] {
                return Err(format!(
                    "master {} does not act before slave {}",
                    self.layers[m.master.index()].path,
                    self.layers[m.slave.index()].path
                ));
            }
            if self.layers[m.master.index()].period_ticks != self.layers[m.slave.index()].period_ticks {
                return Err("master and slave periods differ".into());
            }
        }
        for b in self.inputs.iter().chain(&self.outputs) {
            let port = &hir.ports[b.port.index()];
            match (port.size, b.index) {
                (Some(size), Some(i)) if i < size => {}
                (None, None) => {}
                _ => return Err(format!("binding of port `{}` has a bad index", port.name)),
            }
        }
        Ok(())
    }
}
