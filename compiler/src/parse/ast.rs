//! The syntax tree of one `.nbh` file, exactly as written: no names resolved, no types checked.
//!
//! Every node owns its [`Span`]; there are no lifetimes, so the tree outlives the source text's
//! borrow and later passes can hold it freely. Nodes that failed to parse are absent (their
//! diagnostic was reported) but listed as [`Broken`] in their block, with the name they declare
//! when it could be read; expressions that failed are [`ExprKind::Error`].

use crate::span::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug, Default)]
pub struct File {
    pub items: Vec<Item>,
    /// Items that failed to parse (or the whole file, when its brackets do not balance).
    pub broken: Vec<Broken>,
}

/// A declaration that failed to parse (its error is reported): the keyword that starts it
/// (`sensor`, `agent`, `activation`, ...) and the name it declares, when that could be read.
/// Later passes take the name as declared with an unknown type, so that its uses report nothing
/// more.
#[derive(Clone, Debug, PartialEq)]
pub struct Broken {
    pub keyword: &'static str,
    pub name: Option<Ident>,
    /// The keyword.
    pub span: Span,
}

/// Whether `broken` declares `name` (with any keyword of `keywords`, or any keyword if empty).
pub fn declares(broken: &[Broken], keywords: &[&str], name: &str) -> bool {
    broken.iter().any(|b| {
        (keywords.is_empty() || keywords.contains(&b.keyword)) && b.name.as_ref().is_some_and(|n| n.name == name)
    })
}

/// Whether `broken` has a declaration that starts with `keyword`.
pub fn has(broken: &[Broken], keyword: &str) -> bool {
    broken.iter().any(|b| b.keyword == keyword)
}

#[derive(Clone, Debug)]
pub enum Item {
    Use(Use),
    Const(Const),
    Enum(EnumDef),
    Struct(StructDef),
    ExternFn(ExternFn),
    Component(ComponentDef),
    Hardware(Hardware),
    Agent(Agent),
    Program(Program),
    Test(Test),
}

#[derive(Clone, Debug)]
pub struct Use {
    pub path: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Const {
    pub name: Ident,
    pub ty: TypeRef,
    pub value: Expr,
}

/// `bool`, `int`, `real`, `vec2`, `vec3`, `pose2` or a named enum or struct.
#[derive(Clone, Debug)]
pub struct TypeRef {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct EnumDef {
    pub name: Ident,
    pub variants: Vec<Ident>,
    /// `extern enum ... = "path"`: the Rust type already exists.
    pub rust_path: Option<RustPath>,
    pub is_extern: bool,
}

#[derive(Clone, Debug)]
pub struct StructDef {
    pub name: Ident,
    pub fields: Vec<Param>,
    pub rust_path: Option<RustPath>,
    pub is_extern: bool,
}

#[derive(Clone, Debug)]
pub struct RustPath {
    pub path: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Param {
    pub name: Ident,
    pub ty: TypeRef,
}

#[derive(Clone, Debug)]
pub struct ExternFn {
    pub name: Ident,
    pub params: Vec<Param>,
    pub ret: TypeRef,
    pub rust_path: RustPath,
}

/// `extern component Gait(config: int) = "path" { fn step(...) -> T; }`
#[derive(Clone, Debug)]
pub struct ComponentDef {
    pub name: Ident,
    pub params: Vec<Param>,
    pub rust_path: RustPath,
    pub methods: Vec<Method>,
}

#[derive(Clone, Debug)]
pub struct Method {
    pub name: Ident,
    pub params: Vec<Param>,
    pub ret: TypeRef,
}

#[derive(Clone, Debug)]
pub struct Hardware {
    pub ports: Vec<Port>,
    /// `extern hardware { ... } = "inputs", "outputs";`: the Rust structs the ports are fields of,
    /// as written (the check wants exactly two).
    pub rust_types: Vec<RustPath>,
    pub is_extern: bool,
    /// `hardware` or `extern hardware`: where diagnostics about the whole block point.
    pub head: Span,
    /// Port declarations that failed to parse.
    pub broken: Vec<Broken>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortDirection {
    In,
    Out,
}

#[derive(Clone, Debug)]
pub struct Port {
    pub direction: PortDirection,
    pub name: Ident,
    /// `in servo[24]: ServoState` is an array of 24 ports.
    pub size: Option<(u32, Span)>,
    pub ty: TypeRef,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Agent {
    pub name: Ident,
    pub params: Vec<Param>,
    pub parts: Vec<Part>,
    pub layers: Vec<Layer>,
    /// A member (a part or a layer) failed to parse and was skipped: checks that depend on the
    /// agent's whole list of parts stay quiet rather than report what the syntax error caused.
    pub incomplete: bool,
    /// The members that failed to parse.
    pub broken: Vec<Broken>,
    pub span: Span,
}

/// A child agent: `part left_leg: Leg(side = Side::Left);`
#[derive(Clone, Debug)]
pub struct Part {
    pub name: Ident,
    /// `part joint[6]: ...`: one part per element (expanded by `expand.rs`).
    pub array: Option<Box<ArraySpec>>,
    pub agent: Ident,
    pub args: Vec<NamedArg>,
    pub span: Span,
}

/// `name = value`, or `mirror name = actuator` (which binds a mirror of a part's top layer).
#[derive(Clone, Debug)]
pub struct NamedArg {
    /// The `mirror` keyword, when written.
    pub mirror: Option<Span>,
    pub name: Ident,
    pub value: Expr,
}

#[derive(Clone, Debug)]
pub struct Program {
    pub name: Ident,
    pub period: Option<Duration>,
    pub root: Option<Part>,
    /// Members that failed to parse, and a `period` whose duration is invalid.
    pub broken: Vec<Broken>,
    pub span: Span,
}

/// `test "name" { program P; at 0 s: ball.conf = 0.0; after 1 s: expect active(Search) > 0.9; }`:
/// inputs over time and expectations on a program's activations, actuators and outputs.
#[derive(Clone, Debug)]
pub struct Test {
    pub name: String,
    /// The name's string literal, quotes included.
    pub name_span: Span,
    /// Every `program NAME;` of the test (the check wants at most one).
    pub programs: Vec<Ident>,
    pub steps: Vec<TestStep>,
    pub span: Span,
}

/// `at 1 s: ACTION, ACTION;`
#[derive(Clone, Debug)]
pub struct TestStep {
    pub time: TestTime,
    pub actions: Vec<TestAction>,
    pub span: Span,
}

/// When a step happens. Durations here may be 0 (`at 0 s`).
#[derive(Clone, Copy, Debug)]
pub enum TestTime {
    /// `at T`: T after the start of the test.
    At(Duration),
    /// `after T`: T after the previous step's time (the end of a `during` range).
    After(Duration),
    /// `during A .. B`: every tick from A to B after the start, both included.
    During(Duration, Duration),
}

#[derive(Clone, Debug)]
pub enum TestAction {
    /// `expect CONDITION`
    Expect(Expr),
    /// `port[index].field.field = value`
    Write(TestWrite),
}

#[derive(Clone, Debug)]
pub struct TestWrite {
    pub port: Ident,
    pub index: Option<Expr>,
    pub fields: Vec<Ident>,
    pub value: Expr,
    /// The written place, `port[index].fields`.
    pub place: Span,
    pub span: Span,
}

/// A duration literal, in microseconds (exact: `12 ms`, `0.5 s`, `250 us`).
#[derive(Clone, Copy, Debug)]
pub struct Duration {
    pub micros: u64,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Layer {
    pub name: Ident,
    /// 0 µs when the duration is invalid (reported).
    pub period: Duration,
    pub decls: Vec<Decl>,
    /// Declarations that failed to parse.
    pub broken: Vec<Broken>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum Decl {
    Input(Input),
    Mirror(Mirror),
    Sensor(Sensor),
    Actuator(Actuator),
    Component(ComponentInstance),
    Behavior(Behavior),
    Inhibit(Inhibit),
    Priority(Priority),
}

/// `[4]`, `[m in mates]` or `[k in 1..3]` after a declared name: an array of that many
/// declarations, one per element, named `name[0]`, `name[1]`, ...
#[derive(Clone, Debug)]
pub struct ArraySpec {
    /// The name of the element's index or element; `None` for `[N]`, whose index is `i`.
    pub binder: Option<Ident>,
    pub domain: Domain,
    pub span: Span,
}

/// What a reduction or an array declaration ranges over.
#[derive(Clone, Debug)]
pub enum Domain {
    /// `[N]`: the indices `0 .. N`.
    Count(Expr),
    /// `lo .. hi`: the ints from `lo` to `hi - 1`.
    Range(Expr, Expr),
    /// `mates`: the elements of an array of sensors of this layer.
    Array(Ident),
}

/// `any(m in mates where m.valid: m.time < t)`: `op` over the elements of `domain` that pass
/// `filter`, of `body`.
#[derive(Clone, Debug)]
pub struct Reduce {
    pub op: Ident,
    pub binder: Ident,
    pub domain: Domain,
    pub filter: Option<Expr>,
    pub body: Expr,
}

/// A physical sensor: `input imu: Imu = imu;` or `input state = servo[id];`
#[derive(Clone, Debug)]
pub struct Input {
    pub name: Ident,
    pub array: Option<Box<ArraySpec>>,
    pub ty: Option<TypeRef>,
    pub port: PortRef,
    /// Value of `prev(name)` before the first step.
    pub init: Option<Expr>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct PortRef {
    pub name: Ident,
    pub index: Option<Expr>,
    pub span: Span,
}

/// `mirror gait: vec3 = gait;`, `mirror role: Role = tactics.role;`, or `mirror target: real;`
/// (bound by each parent in its `part` declaration: `part knee: Joint(mirror target = knee)`).
#[derive(Clone, Debug)]
pub struct Mirror {
    pub name: Ident,
    pub ty: TypeRef,
    /// Optional layer name of the source.
    pub layer: Option<Ident>,
    /// The mirrored actuator; `None` when the parent binds it.
    pub actuator: Option<Ident>,
    pub init: Option<Expr>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Sensor {
    pub name: Ident,
    pub array: Option<Box<ArraySpec>>,
    pub ty: Option<TypeRef>,
    pub value: Expr,
    pub init: Option<Expr>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Actuator {
    pub name: Ident,
    /// `actuator angle[6]: ...`: one actuator per element (expanded by `expand.rs`).
    pub array: Option<Box<ArraySpec>>,
    pub ty: TypeRef,
    pub default: Expr,
    pub tau: Option<Expr>,
    pub hold: Option<Span>,
    pub output: Option<PortRef>,
    pub span: Span,
}

/// A stateful native component owned by the layer: `component gait: GaitEngine(period = 0.012);`
#[derive(Clone, Debug)]
pub struct ComponentInstance {
    pub name: Ident,
    pub component: Ident,
    pub args: Vec<NamedArg>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Behavior {
    pub name: Ident,
    /// `follows trunk.GetUp` or `follows trunk.skills.GetUp`: a slave of that master.
    pub follows: Option<Vec<Ident>>,
    pub body: Vec<BehaviorStmt>,
    /// Statements that failed to parse (a broken `activation`, a broken `let`).
    pub broken: Vec<Broken>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum BehaviorStmt {
    Activation(Expr, Span),
    Let(Let),
    Target(Target),
}

#[derive(Clone, Debug)]
pub struct Target {
    pub actuator: Ident,
    /// `angle[2] <- ...` or `angle[k in 0..6] <- ...` (expanded by `expand.rs`).
    pub index: Option<Box<ArraySpec>>,
    pub value: Expr,
    pub tau: Option<Expr>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Let {
    pub name: Ident,
    pub ty: Option<TypeRef>,
    pub value: Expr,
    pub span: Span,
}

/// `inhibit A, B by C, D;`: every name after `by` inhibits every name before it.
#[derive(Clone, Debug)]
pub struct Inhibit {
    pub targets: Vec<Ident>,
    pub by: Vec<Ident>,
    pub span: Span,
}

/// `priority A > B > C;`: highest first; expands to all transitive inhibitions.
#[derive(Clone, Debug)]
pub struct Priority {
    pub chain: Vec<Ident>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnaryOp {
    Neg,
    Not,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinaryOp {
    Or,
    And,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    Add,
    Sub,
    Mul,
    Div,
    Rem,
}

impl BinaryOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinaryOp::Or => "||",
            BinaryOp::And => "&&",
            BinaryOp::Eq => "==",
            BinaryOp::Ne => "!=",
            BinaryOp::Lt => "<",
            BinaryOp::Le => "<=",
            BinaryOp::Gt => ">",
            BinaryOp::Ge => ">=",
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Rem => "%",
        }
    }
}

#[derive(Clone, Debug)]
pub enum ExprKind {
    Int(i64),
    Real(f64),
    Bool(bool),
    Name(Ident),
    /// `Enum::Variant`
    Variant(Ident, Ident),
    Unary(UnaryOp, Box<Expr>),
    Binary(BinaryOp, Box<Expr>, Box<Expr>),
    /// `f(args)`: built-ins, extern functions, `prev`, aggregates.
    Call(Ident, Vec<Expr>),
    /// `component.method(args)`
    MethodCall(Box<Expr>, Ident, Vec<Expr>),
    Field(Box<Expr>, Ident),
    /// `w[k]`: an element of an array of sensors.
    Index(Box<Expr>, Box<Expr>),
    /// `any(m in mates: ...)` and the other reductions.
    Reduce(Box<Reduce>),
    Vector(Vec<Expr>),
    Struct(Ident, Vec<(Ident, Expr)>),
    /// `if c1 { a } else if c2 { b } else { c }`, flat.
    If(Vec<(Expr, Block)>, Box<Block>),
    Block(Box<Block>),
    /// A piece that did not parse; its error was reported.
    Error,
}

#[derive(Clone, Debug)]
pub struct Block {
    pub lets: Vec<Let>,
    pub value: Expr,
    pub span: Span,
}
