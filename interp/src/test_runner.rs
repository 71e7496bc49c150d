//! `nbhc test`: runs the `test` blocks of a checked compilation in the interpreter and reports
//! every failed expectation at its place in the source.
//!
//! Guarantees: each test runs on a fresh robot of its program ([`Machine::new`]: the initial
//! state, every input the default of its port), ticks `0 .. plan.ticks` of the lowered
//! [`TestPlan`]; before tick `n` the test's writes of tick `n` go into the input buffer, which
//! keeps them until written again; after tick `n` every expectation whose range holds `n` is
//! evaluated by the compiler's constant evaluator ([`consts::fold`]: the language's operators
//! and `nbh-builtins`, the arithmetic the robot runs), its operands read from the robot's memory
//! and port buffers. An expectation is reported once, at its first failing tick, with the number
//! of ticks of its range it failed at and the values it read then. A program the interpreter
//! cannot build is an error that names it; nothing else fails, and nothing panics.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Arc;

use nbh_compiler::Checked;
use nbh_compiler::check::consts::{self, NoValue, Value};
use nbh_compiler::diagnostics::{Color, Finding, Label, render_findings};
use nbh_compiler::hir::{Hir, TExprKind, Ty};
use nbh_compiler::span::Span;
use nbh_compiler::testplan::{self, Source, TestPlan};

use crate::layout::Layout;
use crate::program::{Item, Machine, Plan};
use crate::reflect::Word;

/// What running the tests of a compilation gave, in the order of the tests.
pub struct Outcome {
    pub results: Vec<TestResult>,
}

pub struct TestResult {
    /// Index in `Hir::tests`.
    pub test: usize,
    /// In source order of the expectations.
    pub failures: Vec<Failure>,
}

/// An expectation that did not hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Index in the test's `expectations`.
    pub expectation: usize,
    /// The first tick after which it did not hold.
    pub tick: u64,
    /// How many ticks of its range it did not hold after.
    pub failing_ticks: u64,
    pub reason: Reason,
    /// `(operand, value)` of each operand it reads, at `tick`, in the order of the source.
    pub values: Vec<(u32, Value)>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reason {
    /// The condition was `false`.
    False,
    /// The condition has no value: an int overflow or division by zero, a real that is not
    /// finite (an operand that is NaN, say).
    NoValue(NoValue),
}

impl Outcome {
    pub fn passed(&self) -> usize {
        self.results.iter().filter(|r| r.failures.is_empty()).count()
    }

    pub fn failed(&self) -> usize {
        self.results.len() - self.passed()
    }
}

/// Where an operand's value is, once per test.
#[derive(Clone, Copy)]
enum Read {
    Memory(usize),
    Input(usize),
    Output(usize),
}

/// A program built for the interpreter, with its instance paths, shared by its tests.
struct Built {
    plan: Arc<Plan>,
    /// Instance path → its layer instances (indices of the IR's `layers`), bottom to top.
    layers: BTreeMap<String, Vec<usize>>,
}

/// Runs every test of `checked`, which must have no errors. `Err` names a program the
/// interpreter cannot build.
pub fn run(checked: &Checked) -> Result<Outcome, String> {
    let hir = &checked.hir;
    let layout = Layout::new(hir)?;
    let mut built: BTreeMap<&str, Built> = BTreeMap::new();
    let mut results = Vec::new();
    for (index, test) in hir.tests.iter().enumerate() {
        if !built.contains_key(test.program.as_str()) {
            built.insert(&test.program, build(hir, &test.program)?);
        }
        let b = &built[test.program.as_str()];
        results.push(TestResult { test: index, failures: run_one(hir, &layout, b, test)? });
    }
    Ok(Outcome { results })
}

fn build(hir: &Hir, name: &str) -> Result<Built, String> {
    let program = hir.programs.iter().find(|p| p.name == name).ok_or_else(|| format!("no program `{name}`"))?;
    let plan = Plan::build(hir, program).map_err(|e| format!("the interpreter cannot run program `{name}`: {e}"))?;
    let ir = nbh_compiler::lower::lower(hir, program)?;
    let layers = ir.instances.iter().map(|i| (i.path.clone(), i.layers.iter().map(|l| l.index()).collect())).collect();
    Ok(Built { plan: Arc::new(plan), layers })
}

fn run_one(hir: &Hir, layout: &Layout<'_>, built: &Built, test: &TestPlan) -> Result<Vec<Failure>, String> {
    let plan = &built.plan;
    let reads: Vec<Read> = test.operands.iter().map(|o| locate(plan, built, &o.source)).collect::<Result<_, _>>()?;
    // Each write, encoded once: its first word in the input buffer and its words.
    let mut writes = Vec::new();
    for w in &test.writes {
        let port = &plan.ports()[w.port.index()];
        let (offset, ty) = place(hir, layout, port.ty, &w.fields);
        let mut words = vec![0; layout.width(ty)];
        encode(hir, layout, ty, &w.value, &mut words);
        writes.push((w.tick, port.offset + w.index.unwrap_or(0) as usize * port.width + offset, words));
    }
    let mut machine = Machine::new(plan.clone());
    let mut values: Vec<Value> = test.operands.iter().map(|_| Value::Bool(false)).collect();
    let mut failures: Vec<Option<Failure>> = vec![None; test.expectations.len()];
    let mut next_write = 0;
    for tick in 0..test.ticks {
        while let Some((at, to, words)) = writes.get(next_write)
            && *at == tick
        {
            // In range by the plan's guarantees; a broken one writes nothing rather than panic.
            if let Some(place) = machine.inputs_mut().get_mut(*to..*to + words.len()) {
                place.copy_from_slice(words);
            }
            next_write += 1;
        }
        machine.step(None);
        for (e, expectation) in test.expectations.iter().enumerate() {
            if !(expectation.first_tick..=expectation.last_tick).contains(&tick) {
                continue;
            }
            for &i in &expectation.reads {
                let i = i as usize;
                let (words, at) = match reads[i] {
                    Read::Memory(at) => (machine.memory(), at),
                    Read::Input(at) => (machine.inputs(), at),
                    Read::Output(at) => (machine.outputs(), at),
                };
                values[i] = decode(hir, layout, test.operands[i].ty, words.get(at..).unwrap_or(&[]));
            }
            let reason = match consts::fold(&expectation.condition, &hir.const_values, Some(values.as_slice())) {
                Ok(Value::Bool(true)) => continue,
                Ok(_) => Reason::False,
                Err(why) => Reason::NoValue(why),
            };
            match &mut failures[e] {
                Some(f) => f.failing_ticks += 1,
                slot @ None => {
                    let values = expectation.reads.iter().map(|&i| (i, values[i as usize].clone())).collect();
                    *slot = Some(Failure { expectation: e, tick, failing_ticks: 1, reason, values });
                }
            }
        }
    }
    Ok(failures.into_iter().flatten().collect())
}

fn locate(plan: &Plan, built: &Built, source: &Source) -> Result<Read, String> {
    let port_word = |port: nbh_compiler::hir::PortId| plan.ports().get(port.index()).map(|p| p.offset);
    let item = |instance: &str, layer: u32, item: Item| {
        let l = built.layers.get(instance).and_then(|ls| ls.get(layer as usize))?;
        plan.word_of(*l, item)
    };
    let found = match source {
        Source::Input { port } => port_word(*port).map(Read::Input),
        Source::Output { port } => port_word(*port).map(Read::Output),
        Source::Sensor { instance, layer, sensor } => item(instance, *layer, Item::Sensor(sensor.0)).map(Read::Memory),
        Source::Actuator { instance, layer, actuator } => {
            item(instance, *layer, Item::Actuator(actuator.0)).map(Read::Memory)
        }
        Source::Activation { instance, layer, behavior } => {
            item(instance, *layer, Item::Activation(behavior.0)).map(Read::Memory)
        }
    };
    // The check resolved every operand in the same program: this is a contract broken.
    found.ok_or_else(|| format!("internal error: an operand of a test is not in program `{}`", plan.program()))
}

/// The offset of the place `fields` inside a value of type `ty`, and the place's type.
fn place(hir: &Hir, layout: &Layout<'_>, mut ty: Ty, fields: &[u32]) -> (usize, Ty) {
    let mut offset = 0;
    for &f in fields {
        match ty {
            Ty::Struct(id) => {
                offset += layout.field_offset(id, f);
                ty = hir.structs[id.index()].fields.get(f as usize).map_or(Ty::Error, |(_, t)| *t);
            }
            // A component of a vector or pose: one real.
            _ => {
                offset += f as usize;
                ty = Ty::Real;
            }
        }
    }
    (offset, ty)
}

/// `value` as the words of type `ty` (`layout.rs`), bit for bit.
fn encode(hir: &Hir, layout: &Layout<'_>, ty: Ty, value: &Value, out: &mut [Word]) {
    let mut put = |i: usize, w: Word| {
        if let Some(slot) = out.get_mut(i) {
            *slot = w;
        }
    };
    match value {
        Value::Bool(b) => put(0, Word::from(*b)),
        Value::Int(i) => put(0, *i as Word),
        Value::Real(x) => put(0, x.to_bits()),
        Value::Enum(v) => put(0, Word::from(*v)),
        Value::Vec2(v) => v.iter().enumerate().for_each(|(i, x)| put(i, x.to_bits())),
        Value::Vec3(v) | Value::Pose2(v) => v.iter().enumerate().for_each(|(i, x)| put(i, x.to_bits())),
        Value::Struct(fields) => {
            let Ty::Struct(id) = ty else { return };
            for (f, (v, (_, fty))) in fields.iter().zip(&hir.structs[id.index()].fields).enumerate() {
                let at = layout.field_offset(id, f as u32);
                if let Some(rest) = out.get_mut(at..) {
                    encode(hir, layout, *fty, v, rest);
                }
            }
        }
    }
}

/// The value of type `ty` whose words start `words`.
fn decode(hir: &Hir, layout: &Layout<'_>, ty: Ty, words: &[Word]) -> Value {
    let word = |i: usize| words.get(i).copied().unwrap_or(0);
    let real = |i: usize| f64::from_bits(word(i));
    match ty {
        Ty::Bool => Value::Bool(word(0) != 0),
        Ty::Int => Value::Int(word(0) as i64),
        Ty::Real | Ty::Error => Value::Real(real(0)),
        Ty::Enum(_) => Value::Enum(word(0) as u32),
        Ty::Vec2 => Value::Vec2([real(0), real(1)]),
        Ty::Vec3 => Value::Vec3([real(0), real(1), real(2)]),
        Ty::Pose2 => Value::Pose2([real(0), real(1), real(2)]),
        Ty::Struct(id) => Value::Struct(
            hir.structs[id.index()]
                .fields
                .iter()
                .enumerate()
                .map(|(f, (_, fty))| {
                    let at = layout.field_offset(id, f as u32);
                    decode(hir, layout, *fty, words.get(at..).unwrap_or(&[]))
                })
                .collect(),
        ),
    }
}

/// The report, like `cargo test`'s: a line per test, the failed expectations rustc-style, the
/// names of the failed tests and the summary line `test result: ok. 3 passed; 0 failed`.
pub fn render(checked: &Checked, outcome: &Outcome, color: Color) -> String {
    let hir = &checked.hir;
    let mut out = String::new();
    let n = outcome.results.len();
    let _ = writeln!(out, "\nrunning {n} test{}", if n == 1 { "" } else { "s" });
    for r in &outcome.results {
        let verdict = if r.failures.is_empty() { "ok" } else { "FAILED" };
        let _ = writeln!(out, "test {} ... {verdict}", hir.tests[r.test].name);
    }
    let findings: Vec<Finding> =
        outcome.results.iter().flat_map(|r| r.failures.iter().map(|f| finding(hir, &hir.tests[r.test], f))).collect();
    if !findings.is_empty() {
        let _ = write!(out, "\nfailures:\n\n{}", render_findings(&checked.sources, &findings, color));
        let _ = writeln!(out, "failures:");
        for r in outcome.results.iter().filter(|r| !r.failures.is_empty()) {
            let _ = writeln!(out, "    {}", hir.tests[r.test].name);
        }
    }
    let verdict = if outcome.failed() == 0 { "ok" } else { "FAILED" };
    let _ = writeln!(out, "\ntest result: {verdict}. {} passed; {} failed", outcome.passed(), outcome.failed());
    out
}

fn finding(hir: &Hir, test: &TestPlan, f: &Failure) -> Finding {
    let e = &test.expectations[f.expectation];
    let base = test.base_period_us;
    let at = |tick: u64| format!("tick {tick} ({})", testplan::seconds(tick, base));
    let primary = match f.reason {
        Reason::False => "false",
        Reason::NoValue(_) => "no value",
    };
    let mut notes = Vec::new();
    let mut secondary = Vec::new();
    // Each operand's first place in this expectation, with its value.
    let mut first_places: BTreeMap<u32, Span> = BTreeMap::new();
    e.condition.walk(&mut |x| {
        if let TExprKind::Param(i) = x.kind {
            first_places.entry(i).or_insert(x.span);
        }
    });
    for (i, value) in &f.values {
        let operand = &test.operands[*i as usize];
        let text = testplan::format_value(hir, operand.ty, value);
        match first_places.get(i) {
            Some(span) => secondary.push(Label { span: *span, message: format!("{} = {text}", operand.text) }),
            None => notes.push(format!("{} = {text}", operand.text)),
        }
    }
    if let Reason::NoValue(why) = f.reason {
        match no_value(why) {
            (what, Some(span)) => secondary.push(Label { span, message: what }),
            (what, None) => notes.push(what),
        }
    }
    if e.first_tick != e.last_tick {
        let total = e.last_tick - e.first_tick + 1;
        notes.push(format!(
            "it must hold after each of the {total} ticks from {} to {}; it failed after {} of them, first after {}, with the values shown",
            at(e.first_tick),
            at(e.last_tick),
            f.failing_ticks,
            at(f.tick)
        ));
    }
    notes.push(format!("in test \"{}\" of program `{}`", test.name, test.program));
    Finding {
        message: format!("expectation failed after {}", at(f.tick)),
        primary: Label { span: e.span, message: primary.to_string() },
        secondary,
        notes,
    }
}

/// Why a condition has no value, and where.
fn no_value(why: NoValue) -> (String, Option<Span>) {
    match why {
        NoValue::Unknown => ("a value it reads is unknown".to_string(), None),
        NoValue::Overflow(span) => ("this overflows 64-bit `int`".to_string(), Some(span)),
        NoValue::DivisionByZero(span) => ("this divides by zero".to_string(), Some(span)),
        NoValue::NotFinite { span, value } => {
            let is = if value.is_nan() {
                "NaN"
            } else if value > 0.0 {
                "infinite"
            } else {
                "negative infinite"
            };
            (format!("this is {is}"), Some(span))
        }
    }
}
