//! One layer definition → its [`LayerCode`]: the frame layout of an instance and the instructions
//! of `new`, `sense` and `act`, the way `codegen/layer.rs` writes them.
//!
//! The frame holds, at fixed slots, the parameters, the constants, the sensors and their `prev`
//! rings, the actuators and their rings, the activations (`alpha`, `desired`, the masters'), the
//! targets kept for traces, the aggregate values, the `let` locals and the per-step values of
//! `act` (desired and final activations, running maxima, blended actuators, discrete targets);
//! then the temporaries of expressions, reused statement by statement.
//!
//! Guarantees: the instructions follow codegen's order exactly (the same sub-expressions
//! evaluated in the same order, `&&`, `||` and `if` evaluating only what Rust evaluates, `let`s
//! the activation needs computed every step and the others only while the behavior is active,
//! targets only while α > 0, the same built-in functions, inhibition by the same plan of running
//! maxima), so a frame holds the bits of the generated struct's fields after every step; every
//! slot an instruction touches lies inside the frame (checked here, once); `Err` explains a
//! program the interpreter cannot run (an unknown native, an expression with an error).

mod expr;

use std::collections::{BTreeMap, BTreeSet};

use nbh_compiler::hir::*;

use crate::code::{Op, Slot};
use crate::layout::{Layout, Projection};
use crate::natives::{self, NativeComponent, NativeFn};
use crate::reflect::Word;
use crate::trace::{self, ColumnSource};
use expr::{acc_kind, check_arity};

/// Temporaries are numbered apart while compiling and placed after the fixed slots at the end.
const TEMP: Slot = 1 << 31;

/// How a value moves between its `.nbh` words in the frame and the canonical words of a Rust type.
#[derive(Clone, Debug)]
pub struct Marshal {
    pub slot: Slot,
    /// Offset of the canonical words in the argument (or result) buffer.
    pub canon: u32,
    pub canon_width: u32,
    /// `(frame word, canonical word)` pairs, relative to `slot` and `canon`.
    pub map: Projection,
    /// The canonical words of the Rust type's default, for the fields `.nbh` does not declare.
    pub defaults: Vec<Word>,
}

/// What a native call site calls.
#[derive(Clone, Copy)]
pub enum NativeTarget {
    /// Method `method` of the layer's component `component`.
    Method {
        component: u32,
        method: u32,
    },
    Function(&'static NativeFn),
}

/// One `extern fn` call or component method call.
#[derive(Clone)]
pub struct NativeSite {
    pub target: NativeTarget,
    pub args: Vec<Marshal>,
    pub canon_args: usize,
    pub ret: Marshal,
}

/// One component of the layer: its native and its constructor's arguments.
pub struct ComponentInit {
    pub native: &'static NativeComponent,
    pub args: Vec<Marshal>,
    pub canon_args: usize,
}

/// The accumulator of an aggregate, by operation and sample type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccKind {
    MeanReal,
    MeanInt,
    MeanVec2,
    MeanVec3,
    SumReal,
    SumInt,
    SumVec2,
    SumVec3,
    MinReal,
    MinInt,
    MaxReal,
    MaxInt,
    Any,
    All,
    /// The oldest sample of this many words.
    First(u32),
    /// The newest sample of this many words.
    Last(u32),
}

/// The compiled form of one layer definition, shared by all its instances.
pub struct LayerCode {
    /// `agent/layer`, for messages.
    pub name: String,
    /// Words of one instance's frame.
    pub frame: usize,
    /// The frame before `new` runs: constants and defaults in place, parameters to be written.
    pub template: Vec<Word>,
    /// Where each agent parameter lives, with its type.
    pub params: Vec<(Slot, Ty)>,
    pub init: Vec<Op>,
    pub sense: Vec<Op>,
    pub act: Vec<Op>,
    pub sites: Vec<NativeSite>,
    /// Slot lists of [`Op::Inhibit`].
    pub lists: Vec<Slot>,
    pub sensors: Vec<Slot>,
    pub actuators: Vec<Slot>,
    pub alpha: Vec<Slot>,
    /// Per behavior: where a slave receives its master's activation.
    pub masters: Vec<Option<Slot>>,
    pub timers: u32,
    pub since: u32,
    pub hysteresis: u32,
    pub arbiters: u32,
    /// Per aggregate: its accumulator and the accumulator's initial result.
    pub aggregates: Vec<(AccKind, Vec<Word>)>,
    /// Per state slot of the HIR: its aggregate index, for aggregates.
    pub aggregate_of_state: Vec<Option<u32>>,
    pub components: Vec<ComponentInit>,
    pub columns: Vec<ColumnSource>,
    /// The layer's period in seconds (`Self::DT` of the generated struct).
    pub dt: f64,
    /// Largest inhibitor list, canonical argument and result buffers of the natives.
    pub max_list: usize,
    pub max_canon: usize,
}

/// A `prev` ring: `depth` values of `width` words, then the index of the next push.
#[derive(Clone, Copy)]
struct Ring {
    slot: Slot,
    width: u16,
    depth: u16,
}

/// Which code block instructions go to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Block {
    Init,
    Sense,
    Act,
}

struct Compiler<'a> {
    layout: &'a Layout<'a>,
    hir: &'a Hir,
    agent: &'a AgentDef,
    layer: &'a LayerDef,
    template: Vec<Word>,
    temps: Slot,
    temps_max: Slot,
    constants: BTreeMap<Vec<Word>, Slot>,
    block: Block,
    init: Vec<Op>,
    sense: Vec<Op>,
    act: Vec<Op>,
    params: Vec<(Slot, Ty)>,
    sensors: Vec<Slot>,
    sensor_rings: Vec<Option<Ring>>,
    actuators: Vec<Slot>,
    actuator_rings: Vec<Option<Ring>>,
    alpha: Vec<Slot>,
    desired: Vec<Slot>,
    masters: Vec<Option<Slot>>,
    /// Per behavior and target: the slot the target's value is kept in for traces.
    kept: Vec<Vec<Option<Slot>>>,
    aggregate_values: Vec<Option<Slot>>,
    /// Per state slot: its index among the since timers, hystereses or aggregates.
    state_index: Vec<u32>,
    locals: Vec<Slot>,
    sites: Vec<NativeSite>,
    lists: Vec<Slot>,
    since: u32,
    hysteresis: u32,
    aggregates: Vec<(AccKind, Vec<Word>)>,
    aggregate_of_state: Vec<Option<u32>>,
    components: Vec<ComponentInit>,
    arbiters: u32,
}

/// Compiles layer `layer` of `agent`.
pub fn compile(layout: &Layout<'_>, agent: &AgentDef, layer: &LayerDef) -> Result<LayerCode, String> {
    let name = format!("{}/{}", agent.name, layer.name);
    let hir = layout.hir();
    let mut c = Compiler {
        layout,
        hir,
        agent,
        layer,
        template: Vec::new(),
        temps: 0,
        temps_max: 0,
        constants: BTreeMap::new(),
        block: Block::Init,
        init: Vec::new(),
        sense: Vec::new(),
        act: Vec::new(),
        params: Vec::new(),
        sensors: Vec::new(),
        sensor_rings: Vec::new(),
        actuators: Vec::new(),
        actuator_rings: Vec::new(),
        alpha: Vec::new(),
        desired: Vec::new(),
        masters: Vec::new(),
        kept: Vec::new(),
        aggregate_values: Vec::new(),
        state_index: Vec::new(),
        locals: Vec::new(),
        sites: Vec::new(),
        lists: Vec::new(),
        since: 0,
        hysteresis: 0,
        aggregates: Vec::new(),
        aggregate_of_state: Vec::new(),
        components: Vec::new(),
        arbiters: 0,
    };
    c.frame_layout()?;
    c.new_code()?;
    c.block = Block::Sense;
    c.sense_code()?;
    c.block = Block::Act;
    c.act_code()?;
    c.finish(name).map_err(|e| format!("layer `{}` of agent `{}`: {e}", layer.name, agent.name))
}

/// Locals (transitively) read by an expression (`codegen/layer.rs`).
fn locals_of(e: &TExpr, out: &mut BTreeSet<u32>) {
    e.walk(&mut |x| {
        if let TExprKind::Local(id) = x.kind {
            out.insert(id.0);
        }
    });
}

/// Whether values of `ty` have trace columns, and so a kept target (`codegen::layer::traced`).
pub fn traced(ty: Ty) -> bool {
    !matches!(ty, Ty::Struct(_) | Ty::Error)
}

impl Compiler<'_> {
    fn width(&self, ty: Ty) -> u32 {
        self.layout.width(ty) as u32
    }

    fn fixed(&mut self, words: &[Word]) -> Slot {
        let slot = self.template.len() as Slot;
        self.template.extend_from_slice(words);
        slot
    }

    fn zeros(&mut self, n: u32) -> Slot {
        self.fixed(&vec![0; n as usize])
    }

    fn temp(&mut self, width: u32) -> Slot {
        let slot = TEMP | self.temps;
        self.temps += width;
        self.temps_max = self.temps_max.max(self.temps);
        slot
    }

    fn constant(&mut self, words: Vec<Word>) -> Slot {
        if let Some(&slot) = self.constants.get(&words) {
            return slot;
        }
        let slot = self.fixed(&words);
        self.constants.insert(words, slot);
        slot
    }

    fn real(&mut self, v: f64) -> Slot {
        self.constant(vec![v.to_bits()])
    }

    fn emit(&mut self, op: Op) {
        match self.block {
            Block::Init => self.init.push(op),
            Block::Sense => self.sense.push(op),
            Block::Act => self.act.push(op),
        }
    }

    fn here(&self) -> u32 {
        (match self.block {
            Block::Init => self.init.len(),
            Block::Sense => self.sense.len(),
            Block::Act => self.act.len(),
        }) as u32
    }

    fn ops(&mut self) -> &mut Vec<Op> {
        match self.block {
            Block::Init => &mut self.init,
            Block::Sense => &mut self.sense,
            Block::Act => &mut self.act,
        }
    }

    /// Points the jump at `at` to the current end of the block.
    fn patch(&mut self, at: u32) {
        let here = self.here();
        match &mut self.ops()[at as usize] {
            Op::Jump { to }
            | Op::JumpIfFalse { to, .. }
            | Op::JumpIfTrue { to, .. }
            | Op::JumpUnlessPositive { to, .. } => {
                *to = here;
            }
            _ => {}
        }
    }

    fn copy(&mut self, dst: Slot, src: Slot, n: u32) {
        if dst != src && n > 0 {
            self.emit(if n == 1 { Op::Copy1 { dst, src } } else { Op::Copy { dst, src, n } });
        }
    }

    fn ring(&mut self, width: u32, depth: u32) -> Result<Option<Ring>, String> {
        if depth == 0 {
            return Ok(None);
        }
        let (w, d) = (u16::try_from(width), u16::try_from(depth));
        let (Ok(width16), Ok(depth16)) = (w, d) else {
            return Err("a `prev` history is too large for the interpreter".into());
        };
        let slot = self.zeros(width * depth + 1);
        Ok(Some(Ring { slot, width: width16, depth: depth16 }))
    }

    /// Fixed slots of everything the generated struct has as a field.
    fn frame_layout(&mut self) -> Result<(), String> {
        let (hir, layer) = (self.hir, self.layer);
        for (_, ty) in &self.agent.params {
            let w = self.width(*ty);
            let slot = self.zeros(w);
            self.params.push((slot, *ty));
        }
        for s in &layer.sensors {
            let default = self.layout.default_words(s.ty);
            let slot = self.fixed(&default);
            self.sensors.push(slot);
            let ring = self.ring(self.width(s.ty), s.prev_depth)?;
            self.sensor_rings.push(ring);
        }
        for a in &layer.actuators {
            let w = self.width(a.ty);
            let slot = self.zeros(w);
            self.actuators.push(slot);
            let ring = self.ring(w, a.prev_depth)?;
            self.actuator_rings.push(ring);
        }
        for b in &layer.behaviors {
            let alpha = self.zeros(1);
            let desired = self.zeros(1);
            self.alpha.push(alpha);
            self.desired.push(desired);
            let master = if b.master.is_some() { Some(self.zeros(1)) } else { None };
            self.masters.push(master);
        }
        for b in &layer.behaviors {
            let mut kept = Vec::new();
            for t in &b.targets {
                let ty = layer.actuators[t.actuator.index()].ty;
                kept.push(if traced(ty) {
                    let default = self.layout.default_words(ty);
                    Some(self.fixed(&default))
                } else {
                    None
                });
            }
            self.kept.push(kept);
        }
        for st in &layer.states {
            match st {
                StateSlot::Since => {
                    self.state_index.push(self.since);
                    self.since += 1;
                    self.aggregate_values.push(None);
                    self.aggregate_of_state.push(None);
                }
                StateSlot::Hysteresis => {
                    self.state_index.push(self.hysteresis);
                    self.hysteresis += 1;
                    self.aggregate_values.push(None);
                    self.aggregate_of_state.push(None);
                }
                StateSlot::Aggregate { op, input_ty, ty, .. } => {
                    let kind = acc_kind(*op, *input_ty, self.width(*input_ty)).ok_or_else(|| {
                        format!("`{}` of a `{}` has no accumulator", op.name(), hir.type_name(*input_ty))
                    })?;
                    let default = self.layout.default_words(*ty);
                    let index = self.aggregates.len() as u32;
                    self.state_index.push(index);
                    self.aggregate_of_state.push(Some(index));
                    self.aggregates.push((kind, default.clone()));
                    let slot = self.fixed(&default);
                    self.aggregate_values.push(Some(slot));
                }
            }
        }
        for (_, ty) in &layer.locals {
            let w = self.width(*ty);
            let slot = self.zeros(w);
            self.locals.push(slot);
        }
        Ok(())
    }

    /// `new`: sensor inits and actuator defaults (with their rings), component arguments.
    fn new_code(&mut self) -> Result<(), String> {
        let layer = self.layer;
        for (i, s) in layer.sensors.iter().enumerate() {
            if let Some(init) = &s.init {
                let slot = self.sensors[i];
                self.into(init, slot)?;
            }
            if let Some(r) = self.sensor_rings[i] {
                // `PrevRing::new(v)`: every past value is the initial one, the next push at 0.
                for _ in 0..r.depth {
                    self.emit(Op::Push { ring: r.slot, src: self.sensors[i], width: r.width, depth: r.depth });
                }
            }
        }
        for (i, a) in layer.actuators.iter().enumerate() {
            let slot = self.actuators[i];
            self.into(&a.default, slot)?;
            if let Some(r) = self.actuator_rings[i] {
                for _ in 0..r.depth {
                    self.emit(Op::Push { ring: r.slot, src: slot, width: r.width, depth: r.depth });
                }
            }
        }
        for c in &layer.components {
            let def = &self.hir.components[c.component.index()];
            let native = natives::component(&def.rust_path).ok_or_else(|| {
                let known: Vec<&str> = natives::COMPONENTS.iter().map(|n| n.path).collect();
                format!(
                    "`extern component {}` = \"{}\": the interpreter has no such native component (it knows {})",
                    def.name,
                    def.rust_path,
                    known.join(", ")
                )
            })?;
            let shapes = (native.params)();
            let what = format!("the constructor of `extern component {}`", def.name);
            let tys: Vec<Ty> = def.params.iter().map(|(_, t)| *t).collect();
            check_arity(&what, tys.len(), shapes.len())?;
            let mut args = Vec::new();
            let mut canon = 0;
            for (i, (a, shape)) in c.args.iter().zip(&shapes).enumerate() {
                // Arguments live in fixed slots: the constructor reads them after `new` ran.
                let slot = self.zeros(self.width(tys[i]));
                self.into(a, slot)?;
                let m = self.marshal(tys[i], shape, slot, canon, &format!("argument {} of {what}", i + 1))?;
                canon += m.canon_width;
                args.push(m);
            }
            self.components.push(ComponentInit { native, args, canon_args: canon as usize });
            self.temps = 0;
        }
        Ok(())
    }

    /// `sense`: the aggregates, then the sensed derived sensors in dependency order.
    fn sense_code(&mut self) -> Result<(), String> {
        let layer = self.layer;
        for (k, st) in layer.states.iter().enumerate() {
            if let (StateSlot::Aggregate { .. }, Some(slot)) = (st, self.aggregate_values[k]) {
                self.emit(Op::AggregateTake { dst: slot, state: self.state_index[k] });
            }
        }
        self.derived(Phase::Sensed)
    }

    fn derived(&mut self, phase: Phase) -> Result<(), String> {
        let layer = self.layer;
        for id in &layer.sensor_order {
            let s = &layer.sensors[id.index()];
            let SensorKind::Derived { value } = &s.kind else { continue };
            if s.phase == phase {
                let slot = self.sensors[id.index()];
                self.into(value, slot)?;
            }
        }
        Ok(())
    }

    /// `act`, in the order of `codegen::layer::act_body`.
    fn act_code(&mut self) -> Result<(), String> {
        let layer = self.layer;
        self.derived(Phase::Acted)?;
        let n = layer.behaviors.len();
        // The desired activations go straight to their fields: nothing reads them during the step.
        let desired: Vec<Slot> = self.desired.clone();
        let mut early: Vec<BTreeSet<u32>> = Vec::new();
        for b in &layer.behaviors {
            let mut need = BTreeSet::new();
            if let Some(a) = &b.activation {
                locals_of(a, &mut need);
            }
            for (id, v) in b.lets.iter().rev() {
                if need.contains(&id.0) {
                    locals_of(v, &mut need);
                }
            }
            early.push(need);
        }
        for (j, b) in layer.behaviors.iter().enumerate() {
            for (id, v) in &b.lets {
                if early[j].contains(&id.0) {
                    let slot = self.locals[id.index()];
                    self.into(v, slot)?;
                }
            }
            match (&b.activation, self.masters[j]) {
                (Some(act), _) => {
                    let v = self.value(act)?;
                    self.emit(Op::ClampActivation { dst: desired[j], a: v });
                    self.temps = 0;
                }
                (None, Some(master)) => self.emit(Op::ClampActivation { dst: desired[j], a: master }),
                (None, None) => return Err(format!("behavior `{}` has neither an activation nor a master", b.name)),
            }
        }
        let plan = layer.inhibitions.plan(n);
        let maxima: Vec<Slot> = (0..plan.maxima.len()).map(|_| self.zeros(1)).collect();
        let strength = |s: &Strength| match s {
            Strength::Desired(b) => desired[b.index()],
            Strength::Max(i) => maxima[*i as usize],
        };
        for (i, (x, y)) in plan.maxima.iter().enumerate() {
            self.emit(Op::Stronger { dst: maxima[i], a: strength(x), b: strength(y) });
        }
        let mut alpha = Vec::with_capacity(n);
        for (j, b) in layer.behaviors.iter().enumerate() {
            let inhibitors: Vec<Slot> = plan.inhibitors[j].iter().map(strength).collect();
            let a = if b.master.is_some() || inhibitors.is_empty() {
                desired[j]
            } else {
                let dst = self.zeros(1);
                let list = self.lists.len() as u32;
                let count = inhibitors.len() as u32;
                self.lists.extend(inhibitors);
                self.emit(Op::Inhibit { dst, d: desired[j], list, n: count });
                dst
            };
            alpha.push(a);
            self.emit(Op::TimerUpdate { timer: j as u32, alpha: a });
        }
        // Actuator accumulators: a continuous one starts from the previous value (its slot,
        // which nothing writes before the end of the step), a discrete one from an empty arbiter.
        let mut next = Vec::new();
        let mut arbiter = Vec::new();
        let mut arbiters = 0;
        for (k, a) in layer.actuators.iter().enumerate() {
            match &a.kind {
                ActuatorKind::Continuous { .. } => {
                    let w = self.width(a.ty);
                    let slot = self.zeros(w);
                    self.copy(slot, self.actuators[k], w);
                    next.push(slot);
                    arbiter.push(u32::MAX);
                }
                ActuatorKind::Discrete { .. } => {
                    self.emit(Op::ArbiterReset { arbiter: arbiters });
                    next.push(Slot::MAX);
                    arbiter.push(arbiters);
                    arbiters += 1;
                }
            }
        }
        for (j, b) in layer.behaviors.iter().enumerate() {
            if b.targets.is_empty() {
                continue;
            }
            let skip = self.here();
            self.emit(Op::JumpUnlessPositive { a: alpha[j], to: 0 });
            for (id, v) in &b.lets {
                if !early[j].contains(&id.0) {
                    let slot = self.locals[id.index()];
                    self.into(v, slot)?;
                }
            }
            for (k, t) in b.targets.iter().enumerate() {
                let ai = t.actuator.index();
                let act = &layer.actuators[ai];
                let w = self.width(act.ty);
                let value = match self.kept[j][k] {
                    Some(slot) => slot,
                    // Structs are not traced; a discrete target needs its own slot until the end.
                    None => self.zeros(w),
                };
                self.into(&t.value, value)?;
                match (&act.kind, &t.tau) {
                    (ActuatorKind::Continuous { .. }, Some(tau)) => {
                        let tau = self.value(tau)?;
                        let (nx, prev, alpha) = (next[ai], self.actuators[ai], alpha[j]);
                        self.emit(match act.ty {
                            Ty::Vec2 => Op::BlendV2 { next: nx, prev, tau, alpha, value },
                            Ty::Vec3 => Op::BlendV3 { next: nx, prev, tau, alpha, value },
                            _ => Op::BlendR { next: nx, prev, tau, alpha, value },
                        });
                        self.temps = 0;
                    }
                    (ActuatorKind::Continuous { .. }, None) => {
                        return Err(format!("target `{}` of behavior `{}` has no gain", act.name, b.name));
                    }
                    (ActuatorKind::Discrete { .. }, _) => {
                        self.emit(Op::Offer { arbiter: arbiter[ai], alpha: alpha[j], value, n: w })
                    }
                }
            }
            self.patch(skip);
        }
        for (k, a) in layer.actuators.iter().enumerate() {
            let (slot, w) = (self.actuators[k], self.width(a.ty));
            match &a.kind {
                ActuatorKind::Continuous { .. } if a.output.is_some() => self.emit(match a.ty {
                    Ty::Vec2 => Op::GuardV2 { dst: slot, next: next[k] },
                    Ty::Vec3 => Op::GuardV3 { dst: slot, next: next[k] },
                    _ => Op::GuardR { dst: slot, next: next[k] },
                }),
                ActuatorKind::Continuous { .. } => self.copy(slot, next[k], w),
                ActuatorKind::Discrete { hold: true } => {
                    self.emit(Op::ResolveHold { arbiter: arbiter[k], dst: slot, n: w })
                }
                ActuatorKind::Discrete { hold: false } => {
                    let default = self.value(&a.default)?;
                    self.emit(Op::ResolveDefault { arbiter: arbiter[k], dst: slot, default, n: w });
                    self.temps = 0;
                }
            }
        }
        for (field, a) in self.alpha.clone().into_iter().zip(alpha) {
            self.copy(field, a, 1);
        }
        for (i, s) in layer.sensors.iter().enumerate() {
            if let Some(r) = self.sensor_rings[i].filter(|_| s.prev_depth > 0) {
                self.emit(Op::Push { ring: r.slot, src: self.sensors[i], width: r.width, depth: r.depth });
            }
        }
        for (i, a) in layer.actuators.iter().enumerate() {
            if let Some(r) = self.actuator_rings[i].filter(|_| a.prev_depth > 0) {
                self.emit(Op::Push { ring: r.slot, src: self.actuators[i], width: r.width, depth: r.depth });
            }
        }
        self.arbiters = arbiters;
        Ok(())
    }
}

impl Compiler<'_> {
    /// Places the temporaries after the fixed slots and checks every access against the frame.
    fn finish(mut self, name: String) -> Result<LayerCode, String> {
        let base = self.template.len() as Slot;
        let frame = base as usize + self.temps_max as usize;
        let place = |s: &mut Slot| {
            if *s & TEMP != 0 {
                *s = base + (*s & !TEMP);
            }
        };
        let mut problem = None;
        for ops in [&mut self.init, &mut self.sense, &mut self.act] {
            let len = ops.len() as u32;
            for op in ops.iter_mut() {
                op.slots_mut(|s, n| {
                    place(s);
                    if *s as usize + n as usize > frame {
                        problem = Some(format!("slot {s} + {n} outside a frame of {frame} words"));
                    }
                });
                if let Op::Jump { to }
                | Op::JumpIfFalse { to, .. }
                | Op::JumpIfTrue { to, .. }
                | Op::JumpUnlessPositive { to, .. } = op
                    && *to > len
                {
                    problem = Some("a jump outside its code".into());
                }
                if let Op::Inhibit { list, n, .. } = op
                    && (*list + *n) as usize > self.lists.len()
                {
                    problem = Some("an inhibitor list out of range".into());
                }
            }
        }
        for s in &mut self.lists {
            place(s);
        }
        let ret_width = |m: &Marshal| m.canon_width as usize;
        let mut max_canon = 0;
        for site in &mut self.sites {
            for m in site.args.iter_mut().chain(std::iter::once(&mut site.ret)) {
                place(&mut m.slot);
                if m.map.iter().any(|&(h, c)| (m.slot + h) as usize >= frame || c >= m.canon_width) {
                    problem = Some("a native argument outside its frame".into());
                }
            }
            max_canon = max_canon.max(site.canon_args).max(ret_width(&site.ret));
        }
        for c in &self.components {
            max_canon = max_canon.max(c.canon_args);
        }
        if self.lists.iter().any(|&s| s as usize >= frame) {
            problem = Some("an inhibitor outside the frame".into());
        }
        if let Some(p) = problem {
            return Err(format!("internal error in the interpreter's compiler: {p}"));
        }
        self.template.resize(frame, 0);
        let columns = trace::columns(self.layout, self.layer, &self.alpha, &self.desired, &self.kept, &self.actuators);
        let max_list = self.lists.len();
        Ok(LayerCode {
            name,
            frame,
            template: self.template,
            params: self.params,
            init: self.init,
            sense: self.sense,
            act: self.act,
            sites: self.sites,
            lists: self.lists,
            sensors: self.sensors,
            actuators: self.actuators,
            alpha: self.alpha,
            masters: self.masters,
            timers: self.layer.behaviors.len() as u32,
            since: self.since,
            hysteresis: self.hysteresis,
            arbiters: self.arbiters,
            aggregates: self.aggregates,
            aggregate_of_state: self.aggregate_of_state,
            components: self.components,
            columns,
            dt: self.layer.period_us as f64 / 1e6,
            max_list,
            max_canon,
        })
    }
}
