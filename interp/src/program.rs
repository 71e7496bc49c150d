//! A whole program: the compiled layers placed in one memory per robot, the static schedule of the
//! IR as copy lists, and the [`Machine`] that steps it one base tick at a time.
//!
//! [`Plan::build`] lowers a checked program, compiles each layer definition once
//! (`compile.rs`), gives every layer instance its frame in one memory image (after running its
//! `new` code), and turns the IR's links into copies between absolute words: physical inputs
//! from the port buffer, aggregate pushes, mirror and master copies, physical outputs to the port
//! buffer. [`Machine::step`] runs `codegen/robot.rs`'s `step` literally: for each layer due at
//! tick n in sense order, its inputs, `sense`, the pushes into its parents' aggregates; then in
//! act order its mirrors and masters and `act`; then every physical output; then one trace row
//! per due layer.
//!
//! Ports: every port of the program's hardware has its words in the input or the output buffer,
//! in declaration order, an array element after the other; each element is laid out like any
//! value (`layout.rs`). Guarantees: no allocation and no name lookup per tick; the same inputs
//! give the generated program's outputs and trace rows bit for bit.

use std::collections::BTreeMap;
use std::sync::{Arc, OnceLock};

use nbh_compiler::hir::{Hir, PortDirection, ProgramDef, Ty};
use nbh_compiler::ir::{Ir, LayerInstId};
use nbh_runtime::arbitration::Discrete;
use nbh_runtime::guard::FaultCounter;
use nbh_runtime::ports::PortSchema;
use nbh_runtime::timers::{ActiveTimer, Hysteresis, SinceTimer};
use nbh_runtime::trace::{TraceLayout, TraceRecorder, TraceSchema};

use crate::compile::{LayerCode, compile};
use crate::layout::Layout;
use crate::machine::{Accumulator, Ctx, run};
use crate::natives::Component;
use crate::reflect::Word;

/// One hardware port as the interpreter exposes it.
#[derive(Clone, Debug)]
pub struct Port {
    pub name: String,
    pub direction: PortDirection,
    pub ty: Ty,
    /// `Some(n)` for an array of n ports.
    pub size: Option<u32>,
    /// First word of the port in its direction's buffer.
    pub offset: usize,
    /// Words of one element.
    pub width: usize,
    /// The period of the layers bound to it, in base ticks (0: unused), as `PORTS` has it.
    pub period_ticks: u64,
    /// The name suffix and kind of each word of an element (`.pos.x`; `""` for a number).
    pub scalars: Vec<(String, crate::layout::Scalar)>,
}

impl Port {
    /// Elements of the port (1 for a single port).
    pub fn len(&self) -> usize {
        self.size.map_or(1, |n| n as usize)
    }

    /// A port always has at least one element.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// A copy of `n` words.
#[derive(Clone, Copy, Debug)]
struct Transfer {
    from: usize,
    to: usize,
    n: usize,
}

/// One layer instance in the robot's memory.
struct Instance {
    code: usize,
    base: usize,
    period: u64,
    timers: usize,
    since: usize,
    hysteresis: usize,
    aggregates: usize,
    components: usize,
}

struct SenseStep {
    layer: usize,
    /// Port buffer → frame.
    inputs: Vec<Transfer>,
    /// `(source word, accumulator, words)`: samples for the parents' aggregates.
    pushes: Vec<(usize, usize, usize)>,
}

struct ActStep {
    layer: usize,
    /// Mirrors, then masters: memory → memory.
    copies: Vec<Transfer>,
}

/// The compiled form of one program, shared by all its robots.
pub struct Plan {
    program: String,
    base_period_us: u64,
    codes: Vec<LayerCode>,
    instances: Vec<Instance>,
    sense: Vec<SenseStep>,
    act: Vec<ActStep>,
    /// Memory → output buffer.
    outputs: Vec<Transfer>,
    image: Vec<Word>,
    /// Per component (in instance order): its code, its index in the code, canonical arguments.
    components: Vec<(usize, usize, Vec<Word>)>,
    /// Per aggregate (in instance order): its accumulator and initial result.
    accumulators: Vec<(crate::compile::AccKind, Vec<Word>)>,
    timers: usize,
    since: usize,
    hysteresis: usize,
    scratch: (usize, usize, usize),
    ports: Vec<Port>,
    input_defaults: Vec<Word>,
    output_defaults: Vec<Word>,
    layout: TraceLayout,
    schema: OnceLock<&'static TraceSchema>,
    port_schema: OnceLock<&'static [PortSchema]>,
    /// The port table of the robot interface, or why the program is not written against it.
    interface: Result<crate::interface::Table, String>,
}

impl Plan {
    /// Compiles program `program` of the checked `hir` (which must have no errors).
    pub fn build(hir: &Hir, program: &ProgramDef) -> Result<Plan, String> {
        let ir = nbh_compiler::lower::lower(hir, program)?;
        let layout = Layout::new(hir)?;
        Self::from_ir(hir, &ir, &layout).map_err(|e| format!("program `{}`: {e}", program.name))
    }

    fn from_ir(hir: &Hir, ir: &Ir, layout: &Layout<'_>) -> Result<Plan, String> {
        let mut codes = Vec::new();
        let mut code_of = BTreeMap::new();
        let mut instances = Vec::new();
        let (mut mem, mut timers, mut since, mut hysteresis, mut aggregates, mut components) = (0, 0, 0, 0, 0, 0);
        let mut scratch = (0, 0, 0);
        for l in &ir.layers {
            let agent = ir.instances[l.instance.index()].agent;
            let key = (agent.0, l.layer);
            let index = match code_of.get(&key) {
                Some(&i) => i,
                None => {
                    let def = &hir.agents[agent.index()];
                    codes.push(compile(layout, def, &def.layers[l.layer as usize])?);
                    code_of.insert(key, codes.len() - 1);
                    codes.len() - 1
                }
            };
            let code = &codes[index];
            instances.push(Instance {
                code: index,
                base: mem,
                period: l.period_ticks.max(1),
                timers,
                since,
                hysteresis,
                aggregates,
                components,
            });
            mem += code.frame;
            timers += code.timers as usize;
            since += code.since as usize;
            hysteresis += code.hysteresis as usize;
            aggregates += code.aggregates.len();
            components += code.components.len();
            scratch.0 = scratch.0.max(code.arbiters as usize);
            scratch.1 = scratch.1.max(code.max_list);
            scratch.2 = scratch.2.max(code.max_canon);
        }

        // The memory image: each frame's template, its parameters, then its `new` code.
        let mut image = vec![0; mem];
        let mut component_args = Vec::new();
        let mut accumulators = Vec::new();
        for (inst, l) in instances.iter().zip(&ir.layers) {
            let code = &codes[inst.code];
            let frame = &mut image[inst.base..inst.base + code.frame];
            frame.copy_from_slice(&code.template);
            let params = &ir.instances[l.instance.index()].params;
            for ((slot, ty), value) in code.params.iter().zip(params) {
                let mut words = Vec::new();
                layout.encode(value, *ty, &mut words);
                frame[*slot as usize..*slot as usize + words.len()].copy_from_slice(&words);
            }
            let mut arbiters = vec![Discrete::new(); code.arbiters as usize];
            let (mut list, mut canon_args, mut canon_ret) =
                (vec![0.0; code.max_list], vec![0; code.max_canon], vec![0; code.max_canon]);
            let mut faults = FaultCounter::new();
            let mut ctx = Ctx {
                words: frame,
                timers: &mut [],
                since: &mut [],
                hysteresis: &mut [],
                aggregates: &mut [],
                components: &mut [],
                faults: &mut faults,
                arbiters: &mut arbiters,
                list: &mut list,
                canon_args: &mut canon_args,
                canon_ret: &mut canon_ret,
            };
            run(code, &code.init, code.dt, &mut ctx);
            for (k, c) in code.components.iter().enumerate() {
                let mut canon = vec![0; c.canon_args];
                for m in &c.args {
                    crate::machine::marshal_in(m, ctx.words, &mut canon);
                }
                component_args.push((inst.code, k, canon));
            }
            for (kind, init) in &code.aggregates {
                accumulators.push((*kind, init.clone()));
            }
        }

        // Ports.
        let periods = nbh_compiler::codegen::port_periods(hir, ir);
        let mut ports = Vec::new();
        let (mut input_defaults, mut output_defaults) = (Vec::new(), Vec::new());
        for (p, period) in hir.ports.iter().zip(&periods) {
            let width = layout.width(p.ty);
            let buffer = match p.direction {
                PortDirection::In => &mut input_defaults,
                PortDirection::Out => &mut output_defaults,
            };
            let mut scalars = Vec::new();
            layout.scalars(p.ty, "", &mut scalars);
            let port = Port {
                scalars,
                name: p.name.clone(),
                direction: p.direction,
                ty: p.ty,
                size: p.size,
                offset: buffer.len(),
                width,
                period_ticks: *period,
            };
            for _ in 0..port.len() {
                buffer.extend(layout.default_words(p.ty));
            }
            ports.push(port);
        }
        let element = |b: &nbh_compiler::ir::Binding| -> Result<(usize, usize), String> {
            let port = &ports[b.port.index()];
            let i = b.index.unwrap_or(0) as usize;
            if i >= port.len() {
                return Err(format!("element {i} of port `{}` is out of range", port.name));
            }
            Ok((port.offset + i * port.width, port.width))
        };
        let at = |lid: LayerInstId| &instances[lid.index()];
        let code_at = |lid: LayerInstId| &codes[instances[lid.index()].code];

        let mut sense = Vec::new();
        for &lid in &ir.sense_order {
            let inst = at(lid);
            let mut inputs = Vec::new();
            for b in ir.inputs.iter().filter(|b| b.layer == lid) {
                let (from, n) = element(b)?;
                inputs.push(Transfer { from, to: inst.base + code_at(lid).sensors[b.item as usize] as usize, n });
            }
            let mut pushes = Vec::new();
            for a in ir.aggregates.iter().filter(|a| a.from == lid) {
                let to = at(a.to);
                let index = code_at(a.to).aggregate_of_state[a.state.index()]
                    .ok_or("an aggregate link to a state that is no aggregate")?;
                let ty = ir.layer_def(hir, lid).sensors[a.sensor.index()].ty;
                let src = inst.base + code_at(lid).sensors[a.sensor.index()] as usize;
                pushes.push((src, to.aggregates + index as usize, layout.width(ty)));
            }
            sense.push(SenseStep { layer: lid.index(), inputs, pushes });
        }
        let mut act = Vec::new();
        for &lid in &ir.act_order {
            let inst = at(lid);
            let mut copies = Vec::new();
            for m in ir.mirrors.iter().filter(|m| m.to == lid) {
                let ty = ir.layer_def(hir, lid).sensors[m.sensor.index()].ty;
                copies.push(Transfer {
                    from: at(m.from).base + code_at(m.from).actuators[m.actuator.index()] as usize,
                    to: inst.base + code_at(lid).sensors[m.sensor.index()] as usize,
                    n: layout.width(ty),
                });
            }
            for m in ir.masters.iter().filter(|m| m.slave == lid) {
                let to = code_at(lid).masters[m.slave_behavior.index()]
                    .ok_or("a master link to a behavior that is no slave")?;
                copies.push(Transfer {
                    from: at(m.master).base + code_at(m.master).alpha[m.master_behavior.index()] as usize,
                    to: inst.base + to as usize,
                    n: 1,
                });
            }
            act.push(ActStep { layer: lid.index(), copies });
        }
        let mut outputs = Vec::new();
        let mut written_outputs = Vec::new();
        for b in &ir.outputs {
            let (to, n) = element(b)?;
            let from = at(b.layer).base + code_at(b.layer).actuators[b.item as usize] as usize;
            outputs.push(Transfer { from, to, n });
            written_outputs.extend(to..to + n);
        }
        written_outputs.sort_unstable();
        written_outputs.dedup();
        let interface = crate::interface::Table::of(&ir.program, layout, &ports, &written_outputs);
        Ok(Plan {
            program: ir.program.clone(),
            base_period_us: ir.base_period_us,
            codes,
            instances,
            sense,
            act,
            outputs,
            image,
            components: component_args,
            accumulators,
            timers,
            since,
            hysteresis,
            scratch,
            ports,
            input_defaults,
            output_defaults,
            layout: crate::trace::layout(hir, ir),
            schema: OnceLock::new(),
            port_schema: OnceLock::new(),
            interface,
        })
    }

    /// The program's name.
    pub fn program(&self) -> &str {
        &self.program
    }

    /// The base period Δt0 in microseconds.
    pub fn base_period_us(&self) -> u64 {
        self.base_period_us
    }

    /// Every hardware port, in declaration order.
    pub fn ports(&self) -> &[Port] {
        &self.ports
    }

    /// The port named `name` with direction `direction`.
    pub fn port(&self, name: &str, direction: PortDirection) -> Option<&Port> {
        self.ports.iter().find(|p| p.name == name && p.direction == direction)
    }

    /// What the program records: the generated `SCHEMA`, with owned names.
    pub fn trace_layout(&self) -> &TraceLayout {
        &self.layout
    }

    /// The same as a `&'static TraceSchema` (made once per plan, then leaked: the runtime's
    /// drivers take schemas that live forever).
    pub fn schema(&self) -> &'static TraceSchema {
        self.schema.get_or_init(|| crate::trace::leak_schema(&self.layout))
    }

    /// The generated `PORTS` (made once per plan, then leaked like [`Plan::schema`]).
    pub fn port_schema(&self) -> &'static [PortSchema] {
        self.port_schema.get_or_init(|| {
            let ports: Vec<PortSchema> = self
                .ports
                .iter()
                .map(|p| PortSchema {
                    name: Box::leak(p.name.clone().into_boxed_str()),
                    direction: match p.direction {
                        PortDirection::In => nbh_runtime::ports::PortDirection::In,
                        PortDirection::Out => nbh_runtime::ports::PortDirection::Out,
                    },
                    len: p.size,
                    period_ticks: (p.period_ticks > 0).then(|| p.period_ticks.min(u64::from(u32::MAX)) as u32),
                })
                .collect();
            Box::leak(ports.into_boxed_slice())
        })
    }

    /// Words of the input and of the output buffer.
    pub fn buffer_widths(&self) -> (usize, usize) {
        (self.input_defaults.len(), self.output_defaults.len())
    }

    /// The port table of the robot interface, or why the program is not written against it.
    pub(crate) fn interface_table(&self) -> &Result<crate::interface::Table, String> {
        &self.interface
    }

    /// `Ok` if the program is written against the robot interface (an interpreted team).
    pub fn on_interface(&self) -> Result<(), String> {
        self.interface.as_ref().map(|_| ()).map_err(Clone::clone)
    }

    /// Layer instances and their frames' words, for figures.
    pub fn size(&self) -> (usize, usize) {
        (self.instances.len(), self.image.len())
    }

    /// The first word, in a robot's memory ([`Machine::memory`]), of an item of layer instance
    /// `layer` (an index of the IR's `layers`), for reading values from outside (`nbhc test`);
    /// `None` for an index out of range.
    pub fn word_of(&self, layer: usize, item: Item) -> Option<usize> {
        let inst = self.instances.get(layer)?;
        let code = &self.codes[inst.code];
        let slot = match item {
            Item::Sensor(i) => code.sensors.get(i as usize),
            Item::Actuator(i) => code.actuators.get(i as usize),
            Item::Activation(i) => code.alpha.get(i as usize),
        };
        slot.map(|s| inst.base + *s as usize)
    }
}

/// An item of a layer, by its index in the layer definition, for [`Plan::word_of`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Item {
    Sensor(u32),
    Actuator(u32),
    /// A behavior's final activation α of the layer's latest step.
    Activation(u32),
}

/// The state of a robot that is not words, and the scratch space of a step.
struct State {
    timers: Vec<ActiveTimer>,
    since: Vec<SinceTimer>,
    hysteresis: Vec<Hysteresis>,
    aggregates: Vec<Accumulator>,
    components: Vec<Box<dyn Component>>,
    /// Per layer instance.
    faults: Vec<FaultCounter>,
    arbiters: Vec<Discrete<u32>>,
    list: Vec<f64>,
    canon_args: Vec<Word>,
    canon_ret: Vec<Word>,
}

/// One robot running a [`Plan`]: its memory, the state that is not words, its port buffers.
pub struct Machine {
    plan: Arc<Plan>,
    mem: Vec<Word>,
    state: State,
    inputs: Vec<Word>,
    outputs: Vec<Word>,
    tick: u64,
}

/// `to.copy_from_slice(from)`, by hand for the few words of most copies.
#[inline]
fn copy_words(from: &[Word], to: &mut [Word]) {
    if from.len() <= 8 {
        for (t, f) in to.iter_mut().zip(from) {
            *t = *f;
        }
    } else {
        to.copy_from_slice(from);
    }
}

/// Runs `sense` (or `act`) of layer instance `index`.
#[inline]
fn run_layer(plan: &Plan, index: usize, mem: &mut [Word], st: &mut State, sense: bool) {
    let inst = &plan.instances[index];
    let code = &plan.codes[inst.code];
    let mut ctx = Ctx {
        words: &mut mem[inst.base..inst.base + code.frame],
        timers: &mut st.timers[inst.timers..inst.timers + code.timers as usize],
        since: &mut st.since[inst.since..inst.since + code.since as usize],
        hysteresis: &mut st.hysteresis[inst.hysteresis..inst.hysteresis + code.hysteresis as usize],
        aggregates: &mut st.aggregates[inst.aggregates..inst.aggregates + code.aggregates.len()],
        components: &mut st.components[inst.components..inst.components + code.components.len()],
        faults: &mut st.faults[index],
        arbiters: &mut st.arbiters,
        list: &mut st.list,
        canon_args: &mut st.canon_args,
        canon_ret: &mut st.canon_ret,
    };
    run(code, if sense { &code.sense } else { &code.act }, code.dt, &mut ctx);
}

impl Machine {
    /// A robot in its initial state (`Robot::new()`), its inputs and outputs the ports' defaults.
    pub fn new(plan: Arc<Plan>) -> Machine {
        let components =
            plan.components.iter().map(|(code, k, args)| (plan.codes[*code].components[*k].native.new)(args)).collect();
        let aggregates = plan.accumulators.iter().map(|(kind, init)| Accumulator::new(*kind, init)).collect();
        let (arbiters, list, canon) = plan.scratch;
        let state = State {
            timers: vec![ActiveTimer::new(); plan.timers],
            since: vec![SinceTimer::new(); plan.since],
            hysteresis: vec![Hysteresis::new(); plan.hysteresis],
            aggregates,
            components,
            faults: vec![FaultCounter::new(); plan.instances.len()],
            arbiters: vec![Discrete::new(); arbiters],
            list: vec![0.0; list],
            canon_args: vec![0; canon],
            canon_ret: vec![0; canon],
        };
        Machine {
            mem: plan.image.clone(),
            state,
            inputs: plan.input_defaults.clone(),
            outputs: plan.output_defaults.clone(),
            tick: 0,
            plan,
        }
    }

    pub fn plan(&self) -> &Arc<Plan> {
        &self.plan
    }

    /// The input buffer: every `in` port's words (see [`Port`]), read by the layers when due.
    pub fn inputs(&self) -> &[Word] {
        &self.inputs
    }

    /// The input buffer, to fill before a tick.
    pub fn inputs_mut(&mut self) -> &mut [Word] {
        &mut self.inputs
    }

    /// The output buffer: every `out` port's words, written after each tick.
    pub fn outputs(&self) -> &[Word] {
        &self.outputs
    }

    /// Every layer instance's words (see [`Plan::word_of`]).
    pub fn memory(&self) -> &[Word] {
        &self.mem
    }

    /// Base ticks done.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Non-finite values held back from physical actuators so far.
    pub fn faults(&self) -> u64 {
        self.state.faults.iter().map(FaultCounter::count).sum()
    }

    /// One base tick, as the generated `Robot::step` runs it.
    pub fn step(&mut self, trace: Option<&mut TraceRecorder>) {
        let plan = &*self.plan;
        let (mem, st) = (&mut self.mem, &mut self.state);
        let n = self.tick;
        let due = |i: &Instance| i.period == 1 || n.is_multiple_of(i.period);
        // Sense, bottom-up.
        for step in &plan.sense {
            if !due(&plan.instances[step.layer]) {
                continue;
            }
            for t in &step.inputs {
                copy_words(&self.inputs[t.from..t.from + t.n], &mut mem[t.to..t.to + t.n]);
            }
            run_layer(plan, step.layer, mem, st, true);
            for &(src, acc, width) in &step.pushes {
                st.aggregates[acc].push(&mem[src..src + width]);
            }
        }
        // Act, top-down.
        for step in &plan.act {
            if !due(&plan.instances[step.layer]) {
                continue;
            }
            for t in &step.copies {
                crate::machine::move_words(mem, t.from, t.to, t.n);
            }
            run_layer(plan, step.layer, mem, st, false);
        }
        // Physical actuators.
        for t in &plan.outputs {
            copy_words(&mem[t.from..t.from + t.n], &mut self.outputs[t.to..t.to + t.n]);
        }
        if let Some(trace) = trace {
            for (i, inst) in plan.instances.iter().enumerate() {
                if due(inst) {
                    let code = &plan.codes[inst.code];
                    crate::trace::record(trace, i, n, &code.columns, &mem[inst.base..inst.base + code.frame]);
                }
            }
        }
        self.tick = n + 1;
    }
}
