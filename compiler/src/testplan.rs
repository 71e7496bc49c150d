//! The lowered form of a `test` block: what a runner does, tick by tick, to test a program.
//!
//! Guarantees (for a test the check accepted without error): ticks are base ticks of the test's
//! program, fewer than [`MAX_TEST_TICKS`]; `writes` are sorted by tick (source order within a
//! tick) and write `in` ports, with indices in range and field paths that exist in the port's
//! type, and constant values of the written place's type; every expectation is a `bool`
//! [`TExpr`] whose only reads are [`TExprKind::Param`]`(i)` = the value of `operands[i]` after
//! the tick (plus constants, literals and pure built-ins), so [`crate::check::consts::fold`]
//! evaluates it, with the bits the robot would compute; operands name instance paths, layers and
//! items that exist in the program's instance tree (`Ir::instances[..].path`).
//!
//! The meaning of a test (docs/language.md, "Tests"): a fresh program runs ticks
//! `0 .. ticks`; before tick `n` the writes of tick `n` change the inputs, which keep their
//! values until written again (the inputs' defaults before); after tick `n` every expectation
//! whose range holds `n` must be true.

use crate::check::consts::Value;
use crate::hir::{ActuatorId, BehaviorId, Hir, PortId, SensorId, TExpr, Ty};
use crate::span::Span;

/// Longest test: one hour of logical time (300,000 ticks of 12 ms).
pub const MAX_TEST_MICROS: u64 = 3_600_000_000;
/// The most ticks a test can run, whatever the base period: a test of a program with a short
/// base period stays a few seconds of running time too.
pub const MAX_TEST_TICKS: u64 = 1_000_000;

#[derive(Clone, Debug, PartialEq)]
pub struct TestPlan {
    pub name: String,
    /// The test's name (its string literal): where a report about the whole test points.
    pub span: Span,
    /// The program under test, by name (an entry of [`Hir::programs`]).
    pub program: String,
    pub base_period_us: u64,
    /// Ticks to run, `0 .. ticks`: one past the last tick a step names.
    pub ticks: u64,
    /// What the expectations read; `Param(i)` in a condition is `operands[i]`.
    pub operands: Vec<Operand>,
    pub writes: Vec<Write>,
    /// In source order.
    pub expectations: Vec<Expectation>,
}

/// A value of the running program that an expectation reads, after the tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Operand {
    pub source: Source,
    pub ty: Ty,
    /// As first written in the test (`active(trunk.Kick)`, `walk`): how a report names it.
    pub text: String,
    pub span: Span,
}

/// Where an operand's value comes from. `instance` is the instance path in the program's tree
/// (`team.player.trunk`), `layer` the index of the layer in its agent.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Source {
    /// An `in` port (not an array): what the test wrote, else its default.
    Input {
        port: PortId,
    },
    /// An `out` port (not an array): what the program wrote after the tick.
    Output {
        port: PortId,
    },
    Sensor {
        instance: String,
        layer: u32,
        sensor: SensorId,
    },
    Actuator {
        instance: String,
        layer: u32,
        actuator: ActuatorId,
    },
    /// `active(path)`: the behavior's final activation of its layer's latest step.
    Activation {
        instance: String,
        layer: u32,
        behavior: BehaviorId,
    },
}

/// `port[index].fields... = value` before tick `tick`.
#[derive(Clone, Debug, PartialEq)]
pub struct Write {
    pub tick: u64,
    pub port: PortId,
    pub index: Option<u32>,
    /// Field indices from the port's type down: struct fields in declaration order, vector and
    /// pose components `x`, `y`, `z`/`theta` = 0, 1, 2.
    pub fields: Vec<u32>,
    pub value: Value,
    pub span: Span,
}

/// `expect condition` after every tick of `first_tick ..= last_tick`.
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    pub first_tick: u64,
    pub last_tick: u64,
    pub condition: TExpr,
    /// The operands the condition reads, in order of first appearance (for reports).
    pub reads: Vec<u32>,
    pub span: Span,
}

/// The first base tick at or after `micros`: the tick a time point of a test happens at.
pub fn tick_at_or_after(micros: u64, base_period_us: u64) -> u64 {
    micros.div_ceil(base_period_us.max(1))
}

/// Seconds of the start of `tick`, as a report shows them (`1.008 s`).
pub fn seconds(tick: u64, base_period_us: u64) -> String {
    let micros = u128::from(tick) * u128::from(base_period_us);
    let (whole, frac) = (micros / 1_000_000, micros % 1_000_000);
    let frac = format!("{frac:06}");
    let frac = frac.trim_end_matches('0');
    if frac.is_empty() { format!("{whole} s") } else { format!("{whole}.{frac} s") }
}

/// A value as the language writes it: `0.25`, `[0.1, 0.0, -0.3]`, `Game::Playing`,
/// `Percept { pos: [1.0, 0.0], conf: 0.9 }`.
pub fn format_value(hir: &Hir, ty: Ty, value: &Value) -> String {
    let real = |x: f64| {
        // `{:?}` is the shortest text that reads back to the same bits, with a `.0` on whole
        // numbers, as a `real` literal is written.
        format!("{x:?}")
    };
    let list = |xs: &[f64]| xs.iter().map(|x| real(*x)).collect::<Vec<_>>().join(", ");
    match (ty, value) {
        (_, Value::Bool(b)) => b.to_string(),
        (_, Value::Int(i)) => i.to_string(),
        (_, Value::Real(x)) => real(*x),
        (_, Value::Vec2(v)) => format!("[{}]", list(v)),
        (_, Value::Vec3(v)) => format!("[{}]", list(v)),
        (_, Value::Pose2(v)) => format!("pose2({})", list(v)),
        (Ty::Enum(id), Value::Enum(i)) => match hir.enums.get(id.index()) {
            Some(e) => format!("{}::{}", e.name, e.variants.get(*i as usize).map_or("?", String::as_str)),
            None => format!("variant {i}"),
        },
        (_, Value::Enum(i)) => format!("variant {i}"),
        (Ty::Struct(id), Value::Struct(fields)) => match hir.structs.get(id.index()) {
            Some(s) => {
                let inner: Vec<String> = s
                    .fields
                    .iter()
                    .zip(fields)
                    .map(|((name, ty), v)| format!("{name}: {}", format_value(hir, *ty, v)))
                    .collect();
                format!("{} {{ {} }}", s.name, inner.join(", "))
            }
            None => format!("{fields:?}"),
        },
        (_, Value::Struct(fields)) => format!("{fields:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_time_point_is_the_first_tick_at_or_after_it() {
        assert_eq!(tick_at_or_after(0, 12_000), 0);
        assert_eq!(tick_at_or_after(1, 12_000), 1);
        assert_eq!(tick_at_or_after(12_000, 12_000), 1);
        assert_eq!(tick_at_or_after(1_000_000, 12_000), 84);
        assert_eq!(seconds(84, 12_000), "1.008 s");
        assert_eq!(seconds(0, 12_000), "0 s");
        assert_eq!(seconds(250, 12_000), "3 s");
    }

    #[test]
    fn values_are_written_as_the_language_writes_them() {
        let hir = Hir::default();
        assert_eq!(format_value(&hir, Ty::Real, &Value::Real(1.0)), "1.0");
        assert_eq!(format_value(&hir, Ty::Real, &Value::Real(0.1 + 0.2)), "0.30000000000000004");
        assert_eq!(format_value(&hir, Ty::Vec3, &Value::Vec3([0.0, -0.5, 2.0])), "[0.0, -0.5, 2.0]");
        assert_eq!(format_value(&hir, Ty::Bool, &Value::Bool(false)), "false");
    }
}
