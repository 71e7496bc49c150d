//! The checked program: every name resolved, every expression typed, every structural rule of
//! `semantics.md` verified.
//!
//! Guarantees to lowering and codegen (when the check reported no error): ids are valid indices;
//! expression types agree with their uses (ints used as reals are wrapped in
//! [`TExprKind::ToReal`]); each layer's `sensor_order` lists its derived sensors so that every
//! one comes after the sensors it reads (outside `prev`) and sensed ones before acted ones; the
//! inhibition ([`Inhibitions`]: statements and chains as written, linear in the source) is
//! acyclic and inhibits no slave; master/slave
//! references, mirrors and aggregates point at existing items of the right type and period.

use std::collections::BTreeMap;

use crate::parse::ast::{BinaryOp, UnaryOp};
use crate::span::Span;

macro_rules! ids {
    ($($name:ident),*) => {$(
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $name(pub u32);
        impl $name {
            pub fn index(self) -> usize { self.0 as usize }
        }
    )*};
}
/// Typed index types (also used by `ir.rs`).
pub(crate) use ids;

ids!(
    EnumId,
    StructId,
    ConstId,
    FnId,
    ComponentId,
    PortId,
    AgentId,
    SensorId,
    ActuatorId,
    BehaviorId,
    LocalId,
    StateId,
    PartId
);

/// A value type of the language.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Ty {
    Bool,
    Int,
    Real,
    Vec2,
    Vec3,
    Pose2,
    Enum(EnumId),
    Struct(StructId),
    /// The type of something that already failed to check; agrees with everything, so one
    /// mistake gives one error.
    Error,
}

impl Ty {
    /// Continuous actuators can be blended: `a += τ α (g − a)`.
    pub fn is_blendable(self) -> bool {
        matches!(self, Ty::Real | Ty::Vec2 | Ty::Vec3 | Ty::Error)
    }

    pub fn is_numeric(self) -> bool {
        matches!(self, Ty::Int | Ty::Real | Ty::Error)
    }
}

#[derive(Clone, Debug, Default)]
pub struct Hir {
    pub enums: Vec<EnumDef>,
    pub structs: Vec<StructDef>,
    pub consts: Vec<ConstDef>,
    pub functions: Vec<FnDef>,
    pub components: Vec<ComponentDef>,
    pub ports: Vec<PortDef>,
    /// The Rust structs the ports are fields of, when the `hardware` blocks are `extern`
    /// (`None`: codegen generates `Inputs` and `Outputs` itself).
    pub hardware: Option<HardwareTypes>,
    pub agents: Vec<AgentDef>,
    pub programs: Vec<ProgramDef>,
    /// The value of each `const` item (`None` where it could not be computed: reported).
    pub const_values: Vec<Option<crate::check::consts::Value>>,
    /// The `test` blocks that checked, lowered; they never change the program (codegen ignores
    /// them).
    pub tests: Vec<crate::testplan::TestPlan>,
}

impl Hir {
    pub fn type_name(&self, ty: Ty) -> String {
        match ty {
            Ty::Bool => "bool".into(),
            Ty::Int => "int".into(),
            Ty::Real => "real".into(),
            Ty::Vec2 => "vec2".into(),
            Ty::Vec3 => "vec3".into(),
            Ty::Pose2 => "pose2".into(),
            Ty::Enum(id) => self.enums.get(id.index()).map_or("?".into(), |e| e.name.clone()),
            Ty::Struct(id) => self.structs.get(id.index()).map_or("?".into(), |s| s.name.clone()),
            Ty::Error => "{error}".into(),
        }
    }
}

#[derive(Clone, Debug)]
pub struct EnumDef {
    pub name: String,
    pub variants: Vec<String>,
    pub rust_path: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct StructDef {
    pub name: String,
    pub fields: Vec<(String, Ty)>,
    pub rust_path: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct ConstDef {
    pub name: String,
    pub ty: Ty,
    pub value: TExpr,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct FnDef {
    pub name: String,
    pub params: Vec<(String, Ty)>,
    pub ret: Ty,
    pub rust_path: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct ComponentDef {
    pub name: String,
    pub params: Vec<(String, Ty)>,
    pub rust_path: String,
    pub methods: Vec<FnDef>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortDirection {
    In,
    Out,
}

#[derive(Clone, Debug)]
pub struct PortDef {
    pub name: String,
    pub direction: PortDirection,
    /// `Some(n)` for an array of n ports.
    pub size: Option<u32>,
    pub ty: Ty,
    pub span: Span,
}

/// `extern hardware { ... } = "inputs", "outputs";`: every port is a field of one of these Rust
/// structs (`in` ports of `inputs`, `out` ports of `outputs`), with its declared type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HardwareTypes {
    pub inputs: String,
    pub outputs: String,
}

#[derive(Clone, Debug)]
pub struct AgentDef {
    pub name: String,
    pub params: Vec<(String, Ty)>,
    pub parts: Vec<PartDef>,
    /// Bottom to top.
    pub layers: Vec<LayerDef>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct PartDef {
    pub name: String,
    pub agent: AgentId,
    /// One constant expression per parameter of the child, in parameter order (over this
    /// agent's parameters).
    pub args: Vec<TExpr>,
    /// Unbound mirrors of the child's top layer → the actuators that feed them, in the order
    /// written.
    pub bindings: Vec<(String, BindingSource)>,
    pub span: Span,
}

/// The actuator a part declaration binds a parent-bound mirror to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BindingSource {
    /// `x = act`: an actuator of the parent's lowest layer (the layer directly above).
    Parent(String),
    /// `x = part.act` or `x = part.layer.act`: an actuator of a layer of a sibling part (another
    /// part of the same parent), which acts before the mirroring part in the same tick. Without
    /// `layer`, the sibling's top layer.
    Sibling { part: String, layer: Option<String>, actuator: String, span: Span },
}

#[derive(Clone, Debug)]
pub struct ProgramDef {
    pub name: String,
    pub base_period_us: u64,
    pub root: PartDef,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Computed bottom-up in the sense pass.
    Sensed,
    /// Depends on a mirror: computed top-down in the act pass.
    Acted,
}

#[derive(Clone, Debug)]
pub enum SensorKind {
    /// A physical sensor read from a hardware port (`index` over the agent's parameters).
    Input {
        port: PortId,
        index: Option<TExpr>,
    },
    /// The value of an actuator of the layer directly above (sample-and-hold); `None` when
    /// each parent binds it in its part declaration ([`PartDef::bindings`]).
    Mirror {
        actuator: Option<String>,
    },
    Derived {
        value: TExpr,
    },
}

#[derive(Clone, Debug)]
pub struct SensorDef {
    pub name: String,
    pub ty: Ty,
    pub kind: SensorKind,
    /// Value of `prev` before there was a step.
    pub init: Option<TExpr>,
    pub phase: Phase,
    /// Largest `k` of any `prev(name, k)`: the length of its history ring (0 = none).
    pub prev_depth: u32,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ActuatorKind {
    Continuous {
        tau: TExpr,
    },
    /// Arbitrated: the strongest writer with α ≥ 0.5 wins, else the default (or the held value).
    Discrete {
        hold: bool,
    },
}

#[derive(Clone, Debug)]
pub struct ActuatorDef {
    pub name: String,
    pub ty: Ty,
    pub default: TExpr,
    pub kind: ActuatorKind,
    pub output: Option<(PortId, Option<TExpr>)>,
    pub prev_depth: u32,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct ComponentInstance {
    pub name: String,
    pub component: ComponentId,
    pub args: Vec<TExpr>,
    pub span: Span,
}

/// Where a slave behavior takes its activation from: a behavior of a sibling agent.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MasterRef {
    pub part: String,
    pub layer: Option<String>,
    pub behavior: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct BehaviorDef {
    pub name: String,
    /// `None` for slaves.
    pub activation: Option<TExpr>,
    pub master: Option<MasterRef>,
    /// Behavior-level `let`s, evaluated in order before the activation and the targets.
    pub lets: Vec<(LocalId, TExpr)>,
    pub targets: Vec<TargetDef>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct TargetDef {
    pub actuator: ActuatorId,
    pub value: TExpr,
    /// The per-target gain, or the actuator's for continuous actuators; `None` for discrete.
    pub tau: Option<TExpr>,
    pub span: Span,
}

/// One inhibition edge: `inhibitor` inhibits `target` (chains expanded, see
/// [`Inhibitions::edges`]).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Inhibition {
    pub inhibitor: BehaviorId,
    pub target: BehaviorId,
}

/// A layer's inhibition as written, with resolved names, in source order: acyclic, and no slave
/// among the inhibited. Its size is the source's: a chain `A > B > C` means A inhibits B and C
/// and B inhibits C (every transitive pair), but is kept as the chain, so a chain of n behaviors
/// costs n, not n²/2 (see [`Inhibitions::plan`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Inhibitions {
    /// `inhibit targets by inhibitors;`: every inhibitor inhibits every target.
    pub groups: Vec<InhibitGroup>,
    /// `priority A > B > ...;`, highest first: each member inhibits every member after it.
    pub chains: Vec<Vec<BehaviorId>>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct InhibitGroup {
    pub targets: Vec<BehaviorId>,
    pub inhibitors: Vec<BehaviorId>,
}

/// A desired activation, or the largest of several: what inhibits a behavior in the
/// [`InhibitionPlan`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Strength {
    /// `â` of this behavior.
    Desired(BehaviorId),
    /// `maxima[i]` of the plan.
    Max(u32),
}

/// How generated code computes the inhibition rule `α_j = min over k of max(0, â_j − â_k)` in
/// time and space linear in the source: the desired activations of a group's inhibitors, and of
/// the members above each place in a chain, are combined into their maximum first (a running
/// maximum along a chain), and `α_j = inhibit(â_j, [the maxima that reach j])`.
///
/// This gives the same bits as the pairwise rule over every expanded edge, because desired
/// activations are in [+0, 1] without NaN or −0 (`arbitration::clamp_activation`): then `max` of
/// several returns one of them exactly, `x ↦ max(0, â_j − x)` is monotone (IEEE subtraction is
/// correctly rounded, so monotone) and so takes its minimum over a set at the set's maximum, and
/// `min` over values ≥ +0 does not depend on grouping or order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InhibitionPlan {
    /// `maxima[i] = max(a, b)`; each reads only desired activations and earlier maxima.
    pub maxima: Vec<(Strength, Strength)>,
    /// Per behavior, what inhibits it (empty: nothing; it keeps its desired activation).
    pub inhibitors: Vec<Vec<Strength>>,
}

impl Inhibitions {
    /// The plan for a layer of `behaviors` behaviors; linear in the size of `self`.
    pub fn plan(&self, behaviors: usize) -> InhibitionPlan {
        let mut plan = InhibitionPlan { maxima: Vec::new(), inhibitors: vec![Vec::new(); behaviors] };
        let max = |a: Strength, b: Strength, plan: &mut InhibitionPlan| {
            plan.maxima.push((a, b));
            Strength::Max(plan.maxima.len() as u32 - 1)
        };
        for g in &self.groups {
            let Some((first, rest)) = g.inhibitors.split_first() else { continue };
            let mut strongest = Strength::Desired(*first);
            for k in rest {
                strongest = max(strongest, Strength::Desired(*k), &mut plan);
            }
            for t in &g.targets {
                plan.inhibitors[t.index()].push(strongest);
            }
        }
        for chain in &self.chains {
            let Some((first, rest)) = chain.split_first() else { continue };
            // The strongest desired activation above the current member.
            let mut above = Strength::Desired(*first);
            for (i, b) in rest.iter().enumerate() {
                plan.inhibitors[b.index()].push(above);
                if i + 1 < rest.len() {
                    above = max(above, Strength::Desired(*b), &mut plan);
                }
            }
        }
        for list in &mut plan.inhibitors {
            list.sort_unstable();
            list.dedup();
        }
        plan
    }

    /// Every edge, chains expanded to all their pairs, deduplicated and sorted: quadratic in a
    /// chain's length, for pictures and tests; checks and code use [`Self::plan`].
    pub fn edges(&self) -> Vec<Inhibition> {
        let mut edges = std::collections::BTreeSet::new();
        for g in &self.groups {
            for k in &g.inhibitors {
                for t in &g.targets {
                    edges.insert(Inhibition { inhibitor: *k, target: *t });
                }
            }
        }
        for chain in &self.chains {
            for (i, k) in chain.iter().enumerate() {
                for t in &chain[i + 1..] {
                    edges.insert(Inhibition { inhibitor: *k, target: *t });
                }
            }
        }
        edges.into_iter().collect()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AggregateOp {
    Mean,
    Min,
    Max,
    Sum,
    First,
    Last,
    Any,
    All,
}

impl AggregateOp {
    pub fn name(self) -> &'static str {
        match self {
            AggregateOp::Mean => "mean",
            AggregateOp::Min => "min",
            AggregateOp::Max => "max",
            AggregateOp::Sum => "sum",
            AggregateOp::First => "first",
            AggregateOp::Last => "last",
            AggregateOp::Any => "any",
            AggregateOp::All => "all",
        }
    }
}

/// Where an aggregate reads from: a sensor of a child's top layer, or of this agent's layer
/// directly below.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LowerSource {
    Part { part: PartId, sensor: SensorId },
    Layer { layer: u32, sensor: SensorId },
}

/// Per-call-site state of stateful built-ins, a field of the layer struct.
#[derive(Clone, Debug)]
pub enum StateSlot {
    Aggregate { op: AggregateOp, source: LowerSource, input_ty: Ty, ty: Ty },
    Since,
    Hysteresis,
}

#[derive(Clone, Debug)]
pub struct LayerDef {
    pub name: String,
    pub period_us: u64,
    pub sensors: Vec<SensorDef>,
    /// Derived sensors in evaluation order (sensed first, then acted).
    pub sensor_order: Vec<SensorId>,
    pub actuators: Vec<ActuatorDef>,
    pub components: Vec<ComponentInstance>,
    pub behaviors: Vec<BehaviorDef>,
    pub inhibitions: Inhibitions,
    pub states: Vec<StateSlot>,
    /// Types of `let` locals, indexed by [`LocalId`].
    pub locals: Vec<(String, Ty)>,
    pub span: Span,
}

/// Built-in pure functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    Min,
    Max,
    Clamp,
    Abs,
    Sign,
    Sqrt,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Atan2,
    Exp,
    Ln,
    Floor,
    Round,
    Hypot,
    Norm,
    Dot,
    WrapAngle,
    Lerp,
    Ramp,
    Rotate,
    Angle,
    Vec2,
    Vec3,
    Pose2,
    Pose2FromPosition,
    ToReal,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TExpr {
    pub kind: TExprKind,
    pub ty: Ty,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TExprKind {
    Int(i64),
    Real(f64),
    Bool(bool),
    Variant(EnumId, u32),
    Param(u32),
    Const(ConstId),
    Sensor(SensorId),
    /// `prev(sensor, k)`
    PrevSensor(SensorId, u32),
    /// `prev(actuator, k)`
    PrevActuator(ActuatorId, u32),
    /// `active(B)`: B's final activation of the previous step.
    Activation(BehaviorId),
    /// `active_time(B)`: seconds since B's activation became > 0 (0 while inactive).
    ActiveTime(BehaviorId),
    /// A stateful built-in call site (`since`, `hysteresis`, an aggregate) with its state slot.
    Stateful(StateId, Vec<TExpr>),
    Local(LocalId),
    ToReal(Box<TExpr>),
    Unary(UnaryOp, Box<TExpr>),
    Binary(BinaryOp, Box<TExpr>, Box<TExpr>),
    Builtin(Builtin, Vec<TExpr>),
    Call(FnId, Vec<TExpr>),
    /// `component.method(args)` on a component instance of this layer.
    Method {
        component: u32,
        method: u32,
        args: Vec<TExpr>,
    },
    /// Field `index` of a struct, or component of a vector/pose (`x`=0, `y`=1, `z`/`theta`=2).
    Field(Box<TExpr>, u32),
    /// `pose.pos`, `v.xy`
    Position(Box<TExpr>),
    Vector(Vec<TExpr>),
    Struct(StructId, Vec<TExpr>),
    If(Vec<(TExpr, TExpr)>, Box<TExpr>),
    Block(Vec<(LocalId, TExpr)>, Box<TExpr>),
    Error,
}

impl TExpr {
    pub fn error(span: Span) -> Self {
        Self { kind: TExprKind::Error, ty: Ty::Error, span }
    }

    /// Calls `f` on each direct sub-expression, in source order.
    pub fn for_each_child<'a>(&'a self, mut f: impl FnMut(&'a TExpr)) {
        match &self.kind {
            TExprKind::Stateful(_, xs)
            | TExprKind::Builtin(_, xs)
            | TExprKind::Call(_, xs)
            | TExprKind::Vector(xs)
            | TExprKind::Struct(_, xs)
            | TExprKind::Method { args: xs, .. } => xs.iter().for_each(f),
            TExprKind::ToReal(x) | TExprKind::Unary(_, x) | TExprKind::Field(x, _) | TExprKind::Position(x) => f(x),
            TExprKind::Binary(_, l, r) => {
                f(l);
                f(r);
            }
            TExprKind::If(branches, otherwise) => {
                for (c, v) in branches {
                    f(c);
                    f(v);
                }
                f(otherwise);
            }
            TExprKind::Block(lets, value) => {
                lets.iter().for_each(|(_, v)| f(v));
                f(value);
            }
            TExprKind::Int(_)
            | TExprKind::Real(_)
            | TExprKind::Bool(_)
            | TExprKind::Variant(..)
            | TExprKind::Param(_)
            | TExprKind::Const(_)
            | TExprKind::Sensor(_)
            | TExprKind::PrevSensor(..)
            | TExprKind::PrevActuator(..)
            | TExprKind::Activation(_)
            | TExprKind::ActiveTime(_)
            | TExprKind::Local(_)
            | TExprKind::Error => {}
        }
    }

    /// Whether evaluating this expression changes state: it calls `since` or `hysteresis`, or a
    /// method of a component, somewhere inside (`states` are its layer's). Such a call runs each
    /// time the expression around it is evaluated, so the backends evaluate it even where `&&`,
    /// `||` or an `if` would skip it (language.md §11.3): both operands and every branch, left to
    /// right, and then pick the result.
    pub fn changes_state(&self, states: &[StateSlot]) -> bool {
        let mut found = false;
        self.walk(&mut |e| {
            found |= match &e.kind {
                TExprKind::Stateful(id, _) => {
                    matches!(states.get(id.index()), Some(StateSlot::Since | StateSlot::Hysteresis))
                }
                TExprKind::Method { .. } => true,
                _ => false,
            };
        });
        found
    }

    /// Whether an `if` of `branches` and `otherwise` is evaluated eagerly (every condition and
    /// branch in source order, then the pick): a branch or a later condition changes state (see
    /// [`TExpr::changes_state`]). The first condition runs in any case.
    pub fn eager_if(branches: &[(TExpr, TExpr)], otherwise: &TExpr, states: &[StateSlot]) -> bool {
        otherwise.changes_state(states)
            || branches
                .iter()
                .enumerate()
                .any(|(i, (c, v))| (i > 0 && c.changes_state(states)) || v.changes_state(states))
    }

    /// Calls `f` on this expression and every expression inside it, parents first.
    pub fn walk<'a>(&'a self, f: &mut impl FnMut(&'a TExpr)) {
        f(self);
        self.for_each_child(|c| c.walk(f));
    }
}

/// Name → index tables, for lookups by later passes and tools (graph, trace schemas).
pub type NameTable = BTreeMap<String, u32>;
