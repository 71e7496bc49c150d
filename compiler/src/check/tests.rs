//! Checking `test` blocks and lowering each to a [`TestPlan`].
//!
//! Guarantees: every test the check accepts without error has a plan with the guarantees of
//! [`crate::testplan`]; tests never change the checked program (they only read the HIR). Each
//! name in an expectation is resolved, in this order: a `let` of an enclosing block, a global
//! item (a port is an operand, a constant stays a constant), else a path in the program's
//! instance tree: `active(path)` names a behavior, a bare path a sensor or an actuator. A path is
//! any tail of `instance.path.layer.item`, with or without the layer (`player.soccer.Search`,
//! `soccer.Search`, `player.Search`, `Search`), and must name exactly one item (E0602). The
//! rewritten expression, with each operand as a parameter `#i`, is typed by the layer's
//! expression checker, so the language's type rules hold unchanged.

use std::collections::BTreeMap;

use crate::check::Env;
use crate::check::consts::{self, Value};
use crate::check::layer::LayerCx;
use crate::check::programs::MAX_INSTANCES;
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast::{self, ExprKind};
use crate::resolve::Global;
use crate::span::Span;
use crate::suggest;
use crate::testplan::{self, Expectation, Operand, Source, TestPlan, Write};

/// Checks every test of the compilation against the checked `programs`.
pub fn check(
    env: &Env,
    diags: &mut Diagnostics,
    agents: &[Option<AgentDef>],
    programs: &[ProgramDef],
    recursive: bool,
) -> Vec<TestPlan> {
    let mut plans = Vec::new();
    let mut names: BTreeMap<&str, Span> = BTreeMap::new();
    let mut trees: BTreeMap<usize, Tree> = BTreeMap::new();
    for test in &env.g.tests {
        if let Some(first) = names.insert(&test.name, test.name_span) {
            diags.push(
                Diagnostic::error(
                    Code::DuplicateName,
                    format!("test \"{}\" is defined more than once", test.name),
                    test.name_span,
                    "this test reuses the name",
                )
                .with_label(first, "first defined here")
                .with_help("a report names each test; give each one its own name"),
            );
        }
        let Some(program) = select_program(env, diags, test, programs) else { continue };
        // A recursive agent has no finite instance tree (reported by the agent check).
        if recursive {
            continue;
        }
        let tree = trees.entry(program).or_insert_with(|| Tree::build(agents, &programs[program]));
        let mut cx = TestCx { env, diags, tree, program: &programs[program], operands: Vec::new(), scope: Vec::new() };
        if let Some(plan) = cx.test(test) {
            plans.push(plan);
        }
    }
    plans
}

/// The index in `programs` of the program `test` runs, or `None` (reported, or a program
/// whose own errors left it out of `programs`).
fn select_program(env: &Env, diags: &mut Diagnostics, test: &ast::Test, programs: &[ProgramDef]) -> Option<usize> {
    let declared: Vec<&str> = env.g.programs.iter().map(|p| p.name.name.as_str()).collect();
    let name = match test.programs.as_slice() {
        [] => match declared.as_slice() {
            [only] => only.to_string(),
            // A program whose declaration failed (a duplicate name) is not declared: the error
            // about it says what is wrong, and this one would only follow from it.
            [] if diags.has_errors() => return None,
            [] => {
                diags.push(
                    Diagnostic::error(
                        Code::TestProgram,
                        format!("test \"{}\" has no program to run", test.name),
                        test.name_span,
                        "no program in this compilation",
                    )
                    .with_help("check the test together with the files of its program, e.g. `use \"robot.nbh\";`"),
                );
                return None;
            }
            several => {
                diags.push(
                    Diagnostic::error(
                        Code::TestProgram,
                        format!("test \"{}\" does not say which program it runs", test.name),
                        test.name_span,
                        "which program?",
                    )
                    .with_note(format!("the programs are {}", several.join(", ")))
                    .with_help(format!("name one in the test: `program {};`", several[0])),
                );
                return None;
            }
        },
        [one, rest @ ..] => {
            if let Some(second) = rest.first() {
                diags.push(
                    Diagnostic::error(
                        Code::TestProgram,
                        format!("test \"{}\" names more than one program", test.name),
                        second.span,
                        "a second program",
                    )
                    .with_label(one.span, "the first")
                    .with_help("a test runs one program; write a test per program"),
                );
                return None;
            }
            if !declared.contains(&one.name.as_str()) {
                let mut d = Diagnostic::error(
                    Code::TestProgram,
                    format!("unknown program `{}`", one.name),
                    one.span,
                    "not a program",
                );
                d = match suggest::help(&one.name, declared.iter().copied()) {
                    Some(h) => d.with_help(h),
                    None if declared.is_empty() => {
                        d.with_help("check the test together with the files of its program, e.g. `use \"robot.nbh\";`")
                    }
                    None => d.with_help(format!("the programs are {}", declared.join(", "))),
                };
                diags.push(d);
                return None;
            }
            one.name.clone()
        }
    };
    programs.iter().position(|p| p.name == name)
}

/// What a path in a test can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ItemKind {
    Sensor(SensorId),
    Actuator(ActuatorId),
    Behavior(BehaviorId),
}

impl ItemKind {
    fn describe(self) -> &'static str {
        match self {
            ItemKind::Sensor(_) => "a sensor",
            ItemKind::Actuator(_) => "an actuator",
            ItemKind::Behavior(_) => "a behavior",
        }
    }
}

/// One sensor, actuator or behavior of one layer instance.
struct Item {
    instance: u32,
    layer: u32,
    kind: ItemKind,
    ty: Ty,
}

/// The named items of a program's instance tree.
struct Tree {
    /// Instance paths (`team.player.trunk`), in the order `lower.rs` creates them.
    instances: Vec<String>,
    /// Layer names per instance, bottom to top.
    layers: Vec<Vec<String>>,
    /// Items by their own name.
    items: BTreeMap<String, Vec<Item>>,
}

impl Tree {
    fn build(agents: &[Option<AgentDef>], program: &ProgramDef) -> Tree {
        let mut tree = Tree { instances: Vec::new(), layers: Vec::new(), items: BTreeMap::new() };
        // Depth first, parts in order, as `lower::instantiate` numbers instances.
        let mut stack = vec![(program.root.name.clone(), program.root.agent)];
        while let Some((path, agent)) = stack.pop() {
            if tree.instances.len() >= MAX_INSTANCES {
                break; // E0210, reported by the program check
            }
            let Some(Some(def)) = agents.get(agent.index()) else { continue };
            let instance = tree.instances.len() as u32;
            tree.instances.push(path.clone());
            tree.layers.push(def.layers.iter().map(|l| l.name.clone()).collect());
            for (li, layer) in def.layers.iter().enumerate() {
                let mut add = |name: &str, kind, ty| {
                    tree.items.entry(name.to_string()).or_default().push(Item { instance, layer: li as u32, kind, ty });
                };
                for (i, s) in layer.sensors.iter().enumerate() {
                    add(&s.name, ItemKind::Sensor(SensorId(i as u32)), s.ty);
                }
                for (i, a) in layer.actuators.iter().enumerate() {
                    add(&a.name, ItemKind::Actuator(ActuatorId(i as u32)), a.ty);
                }
                for (i, b) in layer.behaviors.iter().enumerate() {
                    add(&b.name, ItemKind::Behavior(BehaviorId(i as u32)), Ty::Real);
                }
            }
            for part in def.parts.iter().rev() {
                stack.push((format!("{path}.{}", part.name), part.agent));
            }
        }
        tree
    }

    /// The full path of an item: `team.player.trunk.skills.Kick`.
    fn full_path(&self, item: &Item, name: &str) -> String {
        let layer = &self.layers[item.instance as usize][item.layer as usize];
        format!("{}.{layer}.{name}", self.instances[item.instance as usize])
    }

    /// Whether `prefix` (the written path without the item's name) is a tail of the item's
    /// instance path, with or without its layer.
    fn matches(&self, item: &Item, prefix: &[&str]) -> bool {
        let segments: Vec<&str> = self.instances[item.instance as usize].split('.').collect();
        let layer = self.layers[item.instance as usize][item.layer as usize].as_str();
        let with_layer: Vec<&str> = segments.iter().copied().chain([layer]).collect();
        with_layer.ends_with(prefix) || segments.ends_with(prefix)
    }

    /// The shortest tail of `item`'s path that names it alone among `among` (for help texts).
    fn shortest_path(&self, item: &Item, name: &str, among: &[&Item]) -> String {
        let segments: Vec<&str> = self.instances[item.instance as usize].split('.').collect();
        for n in 0..=segments.len() {
            let prefix = &segments[segments.len() - n..];
            if among.iter().filter(|o| self.matches(o, prefix)).count() == 1 {
                return prefix.iter().copied().chain([name]).collect::<Vec<_>>().join(".");
            }
        }
        self.full_path(item, name)
    }
}

/// A written path: its segments and where it is.
struct Path<'e> {
    segments: Vec<&'e ast::Ident>,
    span: Span,
}

impl Path<'_> {
    fn text(&self) -> String {
        self.segments.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(".")
    }
}

/// `a.b.c` written as names and fields, or `None` for any other expression.
fn path_of(e: &ast::Expr) -> Option<Path<'_>> {
    match &e.kind {
        ExprKind::Name(id) => Some(Path { segments: vec![id], span: e.span }),
        ExprKind::Field(base, field) => {
            let mut p = path_of(base)?;
            p.segments.push(field);
            p.span = e.span;
            Some(p)
        }
        _ => None,
    }
}

/// The name an operand has in the rewritten expression: not an identifier, so it cannot clash.
fn operand_name(i: usize) -> String {
    format!("#{i}")
}

struct TestCx<'a, 'e> {
    env: &'a Env<'a>,
    diags: &'a mut Diagnostics,
    tree: &'a Tree,
    program: &'a ProgramDef,
    operands: Vec<Operand>,
    /// Names of the `let`s of the blocks around the expression being rewritten.
    scope: Vec<&'e str>,
}

impl<'a, 'e> TestCx<'a, 'e> {
    fn test(&mut self, test: &'e ast::Test) -> Option<TestPlan> {
        let base = self.program.base_period_us;
        let errors_before = self.diags.error_count();
        let mut writes = Vec::new();
        let mut expectations = Vec::new();
        // Where the previous step starts and ends (the next `after` counts from its end), and
        // the last tick any step uses.
        let mut previous = Previous { start: 0, end: 0 };
        let mut last_tick: Option<u64> = None;
        for step in &test.steps {
            // A step at a bad time (reported) still has its actions checked.
            let (first, last) = match self.time(step, previous, base) {
                Some((first, last, start, end)) => {
                    previous = Previous { start, end };
                    last_tick = Some(last_tick.map_or(last, |t| t.max(last)));
                    (first, last)
                }
                None => (0, 0),
            };
            for action in &step.actions {
                match action {
                    ast::TestAction::Write(w) => {
                        if let ast::TestTime::During(..) = step.time {
                            self.diags.push(
                                Diagnostic::error(
                                    Code::TestTime,
                                    "a test writes inputs at a point in time, not over a range",
                                    w.span,
                                    "a write in a `during` range",
                                )
                                .with_help("write it with `at` at the start of the range: an input keeps its value until written again"),
                            );
                            continue;
                        }
                        writes.extend(self.write(w, first));
                    }
                    ast::TestAction::Expect(e) => expectations.extend(self.expectation(e, first, last)),
                }
            }
        }
        if self.diags.error_count() > errors_before {
            return None;
        }
        Some(TestPlan {
            name: test.name.clone(),
            span: test.name_span,
            program: self.program.name.clone(),
            base_period_us: base,
            ticks: last_tick.map_or(0, |t| t + 1),
            operands: std::mem::take(&mut self.operands),
            writes,
            expectations,
        })
    }

    /// The first and last tick of `step`, and its start and end in µs.
    fn time(&mut self, step: &ast::TestStep, previous: Previous, base: u64) -> Option<(u64, u64, u64, u64)> {
        let too_late = |this: &mut Self, micros: u64, span: Span| {
            let limit = testplan::MAX_TEST_MICROS / 1_000_000;
            this.diags.push(
                Diagnostic::error(
                    Code::TestTime,
                    format!(
                        "this step is {} after the start of the test, more than the limit of {limit} s",
                        micros_text(micros)
                    ),
                    span,
                    "too late",
                )
                .with_help("a test runs at most an hour of the robot's time; split it or shorten the times"),
            );
        };
        let before_previous = |this: &mut Self, micros: u64, span: Span| {
            this.diags.push(
                Diagnostic::error(
                    Code::TestTime,
                    format!(
                        "this step, at {}, comes before the previous one, at {}",
                        micros_text(micros),
                        micros_text(previous.start)
                    ),
                    span,
                    "earlier than the step before",
                )
                .with_help("write the steps of a test in time order, or use `after` to count from the previous step"),
            );
        };
        let (start, end, span) = match step.time {
            ast::TestTime::At(t) => (t.micros, t.micros, t.span),
            ast::TestTime::After(d) => {
                let t = previous.end.saturating_add(d.micros);
                (t, t, d.span)
            }
            ast::TestTime::During(a, b) => {
                if b.micros < a.micros {
                    self.diags.push(
                        Diagnostic::error(
                            Code::TestTime,
                            format!(
                                "the range ends at {} before it starts at {}",
                                micros_text(b.micros),
                                micros_text(a.micros)
                            ),
                            a.span.to(b.span),
                            "an empty range",
                        )
                        .with_help("write the earlier time first: `during 0.5 s .. 2 s`"),
                    );
                    return None;
                }
                (a.micros, b.micros, a.span.to(b.span))
            }
        };
        if end > testplan::MAX_TEST_MICROS {
            too_late(self, end, span);
            return None;
        }
        if start < previous.start {
            before_previous(self, start, span);
            return None;
        }
        let first = testplan::tick_at_or_after(start, base);
        let last = match step.time {
            ast::TestTime::During(..) => end / base,
            _ => first,
        };
        if last.max(first) >= testplan::MAX_TEST_TICKS {
            self.diags.push(
                Diagnostic::error(
                    Code::TestTime,
                    format!(
                        "this step is at tick {} of program `{}` (base period {}), beyond the limit of {} ticks",
                        last.max(first),
                        self.program.name,
                        micros_text(base),
                        testplan::MAX_TEST_TICKS
                    ),
                    span,
                    "too many ticks",
                )
                .with_help("a test runs at most a million base ticks; shorten the times"),
            );
            return None;
        }
        if last < first {
            self.diags.push(
                Diagnostic::error(
                    Code::TestTime,
                    format!(
                        "no tick of program `{}` falls between {} and {}: its base period is {}",
                        self.program.name,
                        micros_text(start),
                        micros_text(end),
                        micros_text(base)
                    ),
                    span,
                    "no tick in this range",
                )
                .with_help("make the range at least one base period long"),
            );
            return None;
        }
        Some((first, last, start, end))
    }

    fn write(&mut self, w: &ast::TestWrite, tick: u64) -> Option<Write> {
        let port_id = match self.env.g.lookup(&w.port.name) {
            Some(Global::Port(id)) => id,
            other => {
                let inputs = self.env.hir.ports.iter().filter(|p| p.direction == PortDirection::In);
                let mut d = Diagnostic::error(
                    Code::TestWrite,
                    format!("a test writes input ports, and `{}` is not one", w.port.name),
                    w.port.span,
                    match other {
                        Some(g) => format!("this is {}", crate::resolve::describe(g)),
                        None if self.tree.items.contains_key(&w.port.name) => {
                            "inside the program, not a port".to_string()
                        }
                        None => "not an input port".to_string(),
                    },
                )
                .with_note("a test sets what the robot senses through the `in` ports of its `hardware` blocks");
                if let Some(h) = suggest::help(&w.port.name, inputs.map(|p| p.name.as_str())) {
                    d = d.with_help(h);
                }
                self.diags.push(d);
                return None;
            }
        };
        let port = &self.env.hir.ports[port_id.index()];
        if port.direction == PortDirection::Out {
            self.diags.push(
                Diagnostic::error(
                    Code::TestWrite,
                    format!("`{}` is an output port: the program writes it, a test cannot", port.name),
                    w.port.span,
                    "an `out` port",
                )
                .with_label(port.span, "declared `out` here")
                .with_help(format!("check what the program writes with `expect`, e.g. `expect {} ...`", port.name)),
            );
            return None;
        }
        let index = match (port.size, &w.index) {
            (None, None) => None,
            (Some(size), Some(e)) => {
                let i = self.constant(e, Ty::Int, "the index of a port a test writes")?;
                match i {
                    Value::Int(i) if (0..i64::from(size)).contains(&i) => Some(i as u32),
                    _ => {
                        self.diags.push(
                            Diagnostic::error(
                                Code::BadIndex,
                                format!("index {} is out of range for `{}[{size}]`", value_text(&i), port.name),
                                e.span,
                                "out of range",
                            )
                            .with_help(format!(
                                "indices of `{}` go from 0 to {}",
                                port.name,
                                size - 1
                            )),
                        );
                        return None;
                    }
                }
            }
            (Some(size), None) => {
                self.diags.push(
                    Diagnostic::error(
                        Code::BadIndex,
                        format!("`{}` is an array of {size} ports: a test writes one element at a time", port.name),
                        w.port.span,
                        "no index",
                    )
                    .with_help(format!("write an element, e.g. `{}[0]`", port.name)),
                );
                return None;
            }
            (None, Some(e)) => {
                self.diags.push(
                    Diagnostic::error(
                        Code::BadIndex,
                        format!("`{}` is a single port, not an array", port.name),
                        e.span,
                        "an index of a single port",
                    )
                    .with_help("remove the index"),
                );
                return None;
            }
        };
        let (fields, ty) = self.place_fields(w, port.ty)?;
        if let Some(read) = first_read(self.env, &w.value) {
            self.diags.push(
                Diagnostic::error(
                    Code::NotConstant,
                    format!("a value a test writes must be a constant, but it reads `{}`", read.name),
                    read.span,
                    "not a constant",
                )
                .with_help(
                    "write a literal or a `const`: a test states its inputs, it does not compute them from the program",
                ),
            );
            return None;
        }
        let value = self.constant(&w.value, ty, "a value a test writes")?;
        Some(Write { tick, port: port_id, index, fields, value, span: w.span })
    }

    /// The field indices of `port.a.b` and the type of the place, typed by the expression
    /// checker (`#0.a.b` with `#0` of the port's type), so fields follow the language's rules.
    fn place_fields(&mut self, w: &ast::TestWrite, port_ty: Ty) -> Option<(Vec<u32>, Ty)> {
        let mut place = ast::Expr {
            kind: ExprKind::Name(ast::Ident { name: operand_name(0), span: w.port.span }),
            span: w.port.span,
        };
        for f in &w.fields {
            let span = place.span.to(f.span);
            place = ast::Expr { kind: ExprKind::Field(Box::new(place), f.clone()), span };
        }
        let params = [(operand_name(0), port_ty)];
        let typed = LayerCx::constant(self.env, self.diags, &params, "a place a test writes").expr(&place);
        if typed.ty == Ty::Error {
            return None;
        }
        let mut fields = Vec::new();
        let mut at = &typed;
        loop {
            match &at.kind {
                TExprKind::Field(inner, i) => {
                    fields.push(*i);
                    at = inner;
                }
                TExprKind::Param(_) => break,
                _ => {
                    // `.pos` of a pose and `.xy` of a vec3 are views of two components.
                    self.diags.push(
                        Diagnostic::error(
                            Code::TestWrite,
                            "a test writes one field at a time, and this is two components",
                            at.span,
                            "two components",
                        )
                        .with_help("write `x` and `y` one by one, or the whole value"),
                    );
                    return None;
                }
            }
        }
        fields.reverse();
        Some((fields, typed.ty))
    }

    /// The value of a constant expression of type `want`, or `None` (reported).
    fn constant(&mut self, e: &ast::Expr, want: Ty, what: &'static str) -> Option<Value> {
        let mut cx = LayerCx::constant(self.env, self.diags, &[], what);
        cx.params_allowed = false;
        let typed = cx.typed_constant(e, want, what);
        if typed.ty == Ty::Error {
            return None;
        }
        match consts::fold(&typed, self.env.const_values, None) {
            Ok(v) => Some(v),
            Err(why) => {
                let d = consts::no_value_diagnostic(why, what).unwrap_or_else(|| {
                    Diagnostic::error(
                        Code::NotConstant,
                        format!("{what} cannot be computed at compile time"),
                        e.span,
                        "not computable",
                    )
                });
                self.diags.push(d);
                None
            }
        }
    }

    fn expectation(&mut self, e: &'e ast::Expr, first_tick: u64, last_tick: u64) -> Option<Expectation> {
        let errors_before = self.diags.error_count();
        self.scope.clear();
        let rewritten = self.rewrite(e);
        if self.diags.error_count() > errors_before {
            return None;
        }
        let params: Vec<(String, Ty)> =
            self.operands.iter().enumerate().map(|(i, o)| (operand_name(i), o.ty)).collect();
        let condition = LayerCx::constant(self.env, self.diags, &params, "an expectation").expect(
            &rewritten,
            Ty::Bool,
            "an expectation",
        );
        if condition.ty == Ty::Error || self.diags.error_count() > errors_before {
            return None;
        }
        let mut reads = Vec::new();
        let mut unavailable = None;
        condition.walk(&mut |x| match &x.kind {
            TExprKind::Param(i) if !reads.contains(i) => reads.push(*i),
            TExprKind::Param(_) | TExprKind::Local(_) => {}
            TExprKind::Sensor(_)
            | TExprKind::PrevSensor(..)
            | TExprKind::PrevActuator(..)
            | TExprKind::Activation(_)
            | TExprKind::ActiveTime(_)
            | TExprKind::Stateful(..)
            | TExprKind::Call(..)
            | TExprKind::Method { .. } => unavailable = unavailable.or(Some(x.span)),
            _ => {}
        });
        if let Some(span) = unavailable {
            // The rewrite refuses all of these first; this keeps the plan's guarantee anyway.
            self.not_available(span, "this");
            return None;
        }
        Some(Expectation { first_tick, last_tick, condition, reads, span: e.span })
    }

    fn not_available(&mut self, span: Span, what: &str) {
        self.diags.push(
            Diagnostic::error(
                Code::NotInTest,
                format!("{what} cannot be used in a test"),
                span,
                "not available in a test",
            )
            .with_note("an expectation reads the program's values after a tick: sensors, actuators, `active(Behavior)`, ports, constants and the pure built-ins")
            .with_help("compute it in the program as a sensor and expect that sensor's value"),
        );
    }

    /// `e` with every operand replaced by its parameter name; problems are reported.
    fn rewrite(&mut self, e: &'e ast::Expr) -> ast::Expr {
        let span = e.span;
        let kind = match &e.kind {
            ExprKind::Name(_) | ExprKind::Field(..) if path_of(e).is_some() => return self.value_path(e),
            ExprKind::Call(name, args) => match name.name.as_str() {
                "active" => return self.activation(name, args, span),
                n if crate::check::builtins::SPECIAL.contains(&n)
                    || (matches!(n, "min" | "max") && args.len() == 1) =>
                {
                    let what = match n {
                        "prev" => "`prev` (the history of a value inside the program)".to_string(),
                        "since" | "hysteresis" | "active_time" => format!("the timer `{n}`"),
                        _ => format!("the aggregate `{n}`"),
                    };
                    self.not_available(span, &what);
                    return ast::Expr { kind: ExprKind::Error, span };
                }
                n if matches!(self.env.g.lookup(n), Some(Global::Fn(_))) => {
                    self.not_available(span, &format!("the native function `{n}`"));
                    return ast::Expr { kind: ExprKind::Error, span };
                }
                _ => ExprKind::Call(name.clone(), args.iter().map(|a| self.rewrite(a)).collect()),
            },
            ExprKind::MethodCall(..) => {
                self.not_available(span, "a component method");
                return ast::Expr { kind: ExprKind::Error, span };
            }
            ExprKind::Index(..) | ExprKind::Reduce(..) => {
                self.not_available(span, "an element of a sensor array, or a reduction over one,");
                return ast::Expr { kind: ExprKind::Error, span };
            }
            ExprKind::Field(base, field) => ExprKind::Field(Box::new(self.rewrite(base)), field.clone()),
            ExprKind::Unary(op, x) => ExprKind::Unary(*op, Box::new(self.rewrite(x))),
            ExprKind::Binary(op, l, r) => ExprKind::Binary(*op, Box::new(self.rewrite(l)), Box::new(self.rewrite(r))),
            ExprKind::Vector(xs) => ExprKind::Vector(xs.iter().map(|x| self.rewrite(x)).collect()),
            ExprKind::Struct(name, fields) => {
                ExprKind::Struct(name.clone(), fields.iter().map(|(f, x)| (f.clone(), self.rewrite(x))).collect())
            }
            ExprKind::If(branches, otherwise) => ExprKind::If(
                branches.iter().map(|(c, b)| (self.rewrite(c), self.rewrite_block(b))).collect(),
                Box::new(self.rewrite_block(otherwise)),
            ),
            ExprKind::Block(b) => ExprKind::Block(Box::new(self.rewrite_block(b))),
            other => other.clone(),
        };
        ast::Expr { kind, span }
    }

    fn rewrite_block(&mut self, b: &'e ast::Block) -> ast::Block {
        let depth = self.scope.len();
        let mut lets = Vec::new();
        for l in &b.lets {
            let value = self.rewrite(&l.value);
            lets.push(ast::Let { name: l.name.clone(), ty: l.ty.clone(), value, span: l.span });
            self.scope.push(&l.name.name);
        }
        let value = self.rewrite(&b.value);
        self.scope.truncate(depth);
        ast::Block { lets, value, span: b.span }
    }

    /// A name or `a.b.c` in value position: a local, a global, or a sensor or actuator with
    /// fields after it.
    fn value_path(&mut self, e: &'e ast::Expr) -> ast::Expr {
        let Some(path) = path_of(e) else { return e.clone() };
        let head = path.segments[0];
        if self.scope.contains(&head.name.as_str()) {
            return e.clone();
        }
        match self.env.g.lookup(&head.name) {
            Some(Global::Port(id)) => {
                let port = &self.env.hir.ports[id.index()];
                if let Some(size) = port.size {
                    self.diags.push(
                        Diagnostic::error(
                            Code::TestPath,
                            format!("`{}` is an array of {size} ports: a test reads single ports only", port.name),
                            head.span,
                            "an array port",
                        )
                        .with_help(
                            "read an element through the sensor or actuator bound to it, by its path in the program",
                        ),
                    );
                    return ast::Expr { kind: ExprKind::Error, span: e.span };
                }
                let source = match port.direction {
                    PortDirection::In => Source::Input { port: id },
                    PortDirection::Out => Source::Output { port: id },
                };
                let operand = self.operand(source, port.ty, head.name.clone(), head.span);
                return with_fields(operand, head.span, &path.segments[1..]);
            }
            // Constants, enums and the rest: the expression checker knows them.
            Some(_) => return e.clone(),
            None => {}
        }
        for k in (1..=path.segments.len()).rev() {
            match self.find(&path.segments[..k], |kind| !matches!(kind, ItemKind::Behavior(_))) {
                Found::One(source, ty) => {
                    let written = &path.segments[..k];
                    let span = written[0].span.to(written[k - 1].span);
                    let text = written.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(".");
                    let operand = self.operand(source, ty, text, span);
                    return with_fields(operand, span, &path.segments[k..]);
                }
                Found::Reported => return ast::Expr { kind: ExprKind::Error, span: e.span },
                Found::None => {}
            }
        }
        self.unknown_path(&path, false);
        ast::Expr { kind: ExprKind::Error, span: e.span }
    }

    /// `active(path)`: the activation of the behavior at `path`.
    fn activation(&mut self, name: &ast::Ident, args: &'e [ast::Expr], span: Span) -> ast::Expr {
        let path = match args {
            [arg] => path_of(arg),
            _ => None,
        };
        let Some(path) = path else {
            self.diags.push(
                Diagnostic::error(
                    Code::TestPath,
                    "`active` takes the path of one behavior",
                    span,
                    "not a behavior's path",
                )
                .with_help("write e.g. `active(Search)` or `active(player.soccer.Search)`"),
            );
            return ast::Expr { kind: ExprKind::Error, span };
        };
        match self.find(&path.segments, |kind| matches!(kind, ItemKind::Behavior(_))) {
            Found::One(source, ty) => {
                let operand = self.operand(source, ty, format!("active({})", path.text()), span);
                ast::Expr {
                    kind: ExprKind::Name(ast::Ident { name: operand_name(operand), span: name.span.to(span) }),
                    span,
                }
            }
            Found::Reported => ast::Expr { kind: ExprKind::Error, span },
            Found::None => {
                self.unknown_path(&path, true);
                ast::Expr { kind: ExprKind::Error, span }
            }
        }
    }

    /// The item `segments` names among those `wanted` accepts. `Found::None` when no item of
    /// the last segment's name matches the path at all (the caller may try a shorter path).
    fn find(&mut self, segments: &[&ast::Ident], wanted: impl Fn(ItemKind) -> bool) -> Found {
        let Some((last, prefix)) = segments.split_last() else { return Found::None };
        let prefix: Vec<&str> = prefix.iter().map(|s| s.name.as_str()).collect();
        let Some(items) = self.tree.items.get(&last.name) else { return Found::None };
        let at: Vec<&Item> = items.iter().filter(|i| self.tree.matches(i, &prefix)).collect();
        let span = segments[0].span.to(last.span);
        let text = segments.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(".");
        let of_kind: Vec<&Item> = at.iter().copied().filter(|i| wanted(i.kind)).collect();
        match (of_kind.as_slice(), at.first()) {
            ([one], _) => Found::One(self.source(one), one.ty),
            ([], None) => Found::None,
            ([], Some(other)) => {
                let what = other.kind.describe();
                let mut d = Diagnostic::error(
                    Code::TestPath,
                    format!("`{text}` is {what} of program `{}`", self.program.name),
                    span,
                    what,
                );
                d = match other.kind {
                    ItemKind::Behavior(_) => {
                        d.with_help(format!("a behavior is not a value: its activation is `active({text})`"))
                    }
                    _ => d.with_help("`active` takes a behavior; read a sensor or an actuator by its path alone"),
                };
                self.diags.push(d);
                Found::Reported
            }
            (several, _) => {
                let mut d = Diagnostic::error(
                    Code::TestPath,
                    format!("`{text}` names {} items of program `{}`", several.len(), self.program.name),
                    span,
                    "ambiguous",
                );
                let shown: Vec<String> = several.iter().take(6).map(|i| self.tree.full_path(i, &last.name)).collect();
                let more = if several.len() > 6 { format!(" and {} more", several.len() - 6) } else { String::new() };
                d = d.with_note(format!("they are {}{more}", shown.join(", ")));
                let first = self.tree.shortest_path(several[0], &last.name, several);
                d = d.with_help(format!("write more of the path, e.g. `{first}`"));
                self.diags.push(d);
                Found::Reported
            }
        }
    }

    fn unknown_path(&mut self, path: &Path<'_>, behavior: bool) {
        let text = path.text();
        let what = if behavior { "behavior" } else { "sensor, actuator or port" };
        let mut d = Diagnostic::error(
            Code::TestPath,
            format!("no {what} `{text}` in program `{}`", self.program.name),
            path.span,
            "not found",
        );
        let last = path.segments.last().map_or("", |s| s.name.as_str());
        let wanted = |i: &Item| matches!(i.kind, ItemKind::Behavior(_)) == behavior;
        if let Some(items) = self.tree.items.get(last).filter(|v| v.iter().any(wanted)) {
            let all: Vec<&Item> = items.iter().filter(|i| wanted(i)).collect();
            let shown: Vec<String> =
                all.iter().take(4).map(|i| format!("`{}`", self.tree.shortest_path(i, last, &all))).collect();
            d = d.with_help(format!("there is {}", shown.join(", ")));
        } else {
            let names = self.tree.items.iter().filter(|(_, v)| v.iter().any(wanted)).map(|(n, _)| n.as_str());
            let ports = self.env.hir.ports.iter().filter(|_| !behavior).map(|p| p.name.as_str());
            if let Some(h) = suggest::help(last, names.chain(ports)) {
                d = d.with_help(h);
            } else if behavior {
                d = d.with_help(
                    "`active` takes a behavior of the program's instance tree, e.g. `active(player.soccer.Search)`",
                );
            } else {
                d = d.with_help(
                    "a test reads ports, and the sensors and actuators of the program's instance tree by their path",
                );
            }
        }
        self.diags.push(d);
    }

    fn source(&self, item: &Item) -> Source {
        let instance = self.tree.instances[item.instance as usize].clone();
        match item.kind {
            ItemKind::Sensor(sensor) => Source::Sensor { instance, layer: item.layer, sensor },
            ItemKind::Actuator(actuator) => Source::Actuator { instance, layer: item.layer, actuator },
            ItemKind::Behavior(behavior) => Source::Activation { instance, layer: item.layer, behavior },
        }
    }

    /// The index of the operand for `source`, added if new.
    fn operand(&mut self, source: Source, ty: Ty, text: String, span: Span) -> usize {
        if let Some(i) = self.operands.iter().position(|o| o.source == source) {
            return i;
        }
        self.operands.push(Operand { source, ty, text, span });
        self.operands.len() - 1
    }
}

/// The time span of the step before, in µs (a point: `start == end`).
#[derive(Clone, Copy)]
struct Previous {
    start: u64,
    end: u64,
}

enum Found {
    One(Source, Ty),
    /// Something of the wrong kind or several things: reported.
    Reported,
    None,
}

/// The operand's parameter with `fields` applied.
fn with_fields(operand: usize, span: Span, fields: &[&ast::Ident]) -> ast::Expr {
    let mut e = ast::Expr { kind: ExprKind::Name(ast::Ident { name: operand_name(operand), span }), span };
    for f in fields {
        let span = e.span.to(f.span);
        e = ast::Expr { kind: ExprKind::Field(Box::new(e), (*f).clone()), span };
    }
    e
}

/// The first name in `e` that reads a port, if any (a written value must be a constant).
fn first_read<'e>(env: &Env, e: &'e ast::Expr) -> Option<&'e ast::Ident> {
    let mut found = None;
    walk_ast(e, &mut |x| {
        if let ExprKind::Name(id) = &x.kind
            && found.is_none()
            && matches!(env.g.lookup(&id.name), Some(Global::Port(_)))
        {
            found = Some(id);
        }
    });
    found
}

/// Calls `f` on `e` and every expression inside it.
fn walk_ast<'e>(e: &'e ast::Expr, f: &mut dyn FnMut(&'e ast::Expr)) {
    f(e);
    let block = |b: &'e ast::Block, f: &mut dyn FnMut(&'e ast::Expr)| {
        for l in &b.lets {
            walk_ast(&l.value, f);
        }
        walk_ast(&b.value, f);
    };
    match &e.kind {
        ExprKind::Unary(_, x) | ExprKind::Field(x, _) => walk_ast(x, f),
        ExprKind::Index(a, k) => {
            walk_ast(a, f);
            walk_ast(k, f);
        }
        ExprKind::Reduce(r) => {
            match &r.domain {
                ast::Domain::Range(lo, hi) => {
                    walk_ast(lo, f);
                    walk_ast(hi, f);
                }
                ast::Domain::Count(n) => walk_ast(n, f),
                ast::Domain::Array(_) => {}
            }
            if let Some(p) = &r.filter {
                walk_ast(p, f);
            }
            walk_ast(&r.body, f);
        }
        ExprKind::Binary(_, l, r) => {
            walk_ast(l, f);
            walk_ast(r, f);
        }
        ExprKind::Call(_, xs) | ExprKind::Vector(xs) => xs.iter().for_each(|x| walk_ast(x, f)),
        ExprKind::MethodCall(r, _, xs) => {
            walk_ast(r, f);
            xs.iter().for_each(|x| walk_ast(x, f));
        }
        ExprKind::Struct(_, fields) => fields.iter().for_each(|(_, x)| walk_ast(x, f)),
        ExprKind::If(branches, otherwise) => {
            for (c, b) in branches {
                walk_ast(c, f);
                block(b, f);
            }
            block(otherwise, f);
        }
        ExprKind::Block(b) => block(b, f),
        ExprKind::Int(_)
        | ExprKind::Real(_)
        | ExprKind::Bool(_)
        | ExprKind::Name(_)
        | ExprKind::Variant(..)
        | ExprKind::Error => {}
    }
}

fn micros_text(micros: u64) -> String {
    testplan::seconds(micros, 1)
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Int(i) => i.to_string(),
        other => format!("{other:?}"),
    }
}
