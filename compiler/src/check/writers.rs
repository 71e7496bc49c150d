//! Warnings about how the behaviors of one layer share its actuators and inhibit each other:
//! W0504 (gains of the writers of a continuous actuator can sum above 1), W0505 (a behavior
//! inhibited by a behavior that is always fully active), W0506 (a discrete actuator that two
//! behaviors can write with equal activation, so declaration order decides).
//!
//! What the checks assume, so that they warn only about what can happen:
//!
//! - A desired activation `â` that is a constant has that value (clamped to [0, 1]); every other
//!   one (sensors, `active`, a slave's master) can take any value in [0, 1], independently of
//!   the others. Activations computed from the same sensor are not known to exclude each other.
//! - Two behaviors *exclude* each other when one inhibits the other (an `inhibit` statement or a
//!   `priority` chain, with the chain's transitive pairs: `α_j ≤ 1 − â_k` when `k` inhibits `j`),
//!   or when their activations are never above 0 at the same step (`exclusive.rs`: conditions on
//!   the same `bool` or enum sensor, like `game == Game::Playing` and `game == Game::Set`).
//! - W0504 and W0506 evaluate concrete *scenarios* with the inhibition rule: writers that do
//!   not exclude each other at their largest desired activation (an upper bound: constants,
//!   `if` branches, `min`, `max`, `ramp`; 1 otherwise), every other non-constant behavior at 0.
//!   A warning names a scenario that the rule really produces, so it is never about something
//!   impossible under these assumptions; W0504 picks the writers by a bounded branch and bound
//!   search, so a scenario it does not reach within its budget is not reported.
//!   Gains that depend on agent parameters are left out (they count as 0), and so are slaves:
//!   their activation is their master's, and whether masters exclude each other is decided in
//!   the masters' agent. An actuator with more than [`MAX_WRITERS`] writers is not checked.
//! - W0505 uses the rule as written: inhibition subtracts the inhibitor's *desired* activation, so
//!   an inhibitor whose activation is a constant ≥ 1 silences its targets whether or not it is
//!   itself inhibited.

use crate::check::Env;
use crate::check::consts;
use crate::check::exclusive::{Guard, Guards};
use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::*;
use crate::parse::ast;
use crate::span::Span;

/// Actuators with more writers than this are not checked (the pair searches are quadratic).
pub const MAX_WRITERS: usize = 256;
/// How many inhibitors the scenario evaluations of one layer may look at in all; past it the
/// remaining checks of the layer warn about nothing, so no input makes them slow.
pub const WORK_BUDGET: usize = 1 << 22;

/// Where a behavior occurs in the layer's inhibition statements.
#[derive(Clone, Copy)]
enum Role {
    /// A target of group `g`.
    Target(usize),
    /// An inhibitor of group `g`.
    Inhibitor(usize),
    /// Position `p` of chain `c`.
    Chain(usize, usize),
}

struct Layer<'a> {
    behaviors: &'a [BehaviorDef],
    inhibitions: &'a Inhibitions,
    /// Per behavior, its constant desired activation (clamped), or `None` when it varies.
    constant: Vec<Option<f64>>,
    /// Per behavior, where it occurs in the inhibition statements.
    roles: Vec<Vec<Role>>,
    /// Per behavior, what holds while its activation is above 0.
    guards: Vec<Guard>,
    /// Per behavior, the largest desired activation it can have (clamped to [0, 1]).
    most: Vec<f64>,
    /// Statement members the scenario evaluations may still visit (see [`WORK_BUDGET`]).
    budget: std::cell::Cell<usize>,
}

impl Layer<'_> {
    /// Whether `i` and `j` cannot both be fully active: one inhibits the other, or their
    /// activations are never above 0 together.
    fn exclude(&self, i: usize, j: usize) -> bool {
        self.guards[i].excludes(&self.guards[j]) || self.inhibit(i, j)
    }

    /// Whether one of `i` and `j` inhibits the other.
    fn inhibit(&self, i: usize, j: usize) -> bool {
        self.roles[i].iter().any(|a| {
            self.roles[j].iter().any(|b| match (*a, *b) {
                (Role::Target(g), Role::Inhibitor(h)) | (Role::Inhibitor(g), Role::Target(h)) => g == h,
                (Role::Chain(c, p), Role::Chain(d, q)) => c == d && p != q,
                _ => false,
            })
        })
    }

    /// The final activation of `j` when the desired activations are `desired`; 0 once the work
    /// budget is spent (which can only hide a warning).
    fn final_activation(&self, j: usize, desired: &[f64]) -> f64 {
        let mut strongest: Option<f64> = None;
        for role in &self.roles[j] {
            let inhibitors = match *role {
                Role::Target(g) => &self.inhibitions.groups[g].inhibitors[..],
                Role::Chain(c, p) if p > 0 => &self.inhibitions.chains[c][..p],
                _ => continue,
            };
            let Some(left) = self.budget.get().checked_sub(inhibitors.len()) else {
                self.budget.set(0);
                return 0.0;
            };
            self.budget.set(left);
            let m = inhibitors.iter().map(|k| desired[k.index()]).fold(0.0, f64::max);
            strongest = Some(strongest.map_or(m, |s: f64| s.max(m)));
        }
        match strongest {
            Some(m) => (desired[j] - m).max(0.0),
            None => desired[j],
        }
    }

    /// The desired activations of no scenario: the constants, every other one at 0.
    fn base(&self) -> Vec<f64> {
        self.constant.iter().map(|c| c.unwrap_or(0.0)).collect()
    }

    /// Runs `f` on the desired activations of a scenario: [`Self::base`] with the `chosen`
    /// behaviors that are not constant at the given values (at most their largest).
    fn scenario<T>(&self, chosen: &[(usize, f64)], desired: &mut [f64], f: impl FnOnce(&[f64]) -> T) -> T {
        for &(j, value) in chosen {
            if self.constant[j].is_none() {
                desired[j] = value.min(self.most[j]);
            }
        }
        let result = f(desired);
        for &(j, _) in chosen {
            desired[j] = self.constant[j].unwrap_or(0.0);
        }
        result
    }
}

/// The three warnings for one checked layer.
pub fn layer(
    env: &Env,
    diags: &mut Diagnostics,
    layer_ast: &ast::Layer,
    sensors: &[SensorDef],
    actuators: &[ActuatorDef],
    behaviors: &[BehaviorDef],
    inhibitions: &Inhibitions,
) {
    let constant = behaviors
        .iter()
        .map(|b| match (&b.master, &b.activation) {
            (None, Some(a)) => consts::eval_real(a, env).map(|v| v.clamp(0.0, 1.0)),
            _ => None,
        })
        .collect();
    let mut roles = vec![Vec::new(); behaviors.len()];
    for (g, group) in inhibitions.groups.iter().enumerate() {
        group.targets.iter().for_each(|t| roles[t.index()].push(Role::Target(g)));
        group.inhibitors.iter().for_each(|k| roles[k.index()].push(Role::Inhibitor(g)));
    }
    for (c, chain) in inhibitions.chains.iter().enumerate() {
        chain.iter().enumerate().for_each(|(p, b)| roles[b.index()].push(Role::Chain(c, p)));
    }
    let cx = Guards { env, sensors };
    fn own(b: &BehaviorDef) -> Option<&TExpr> {
        b.activation.as_ref().filter(|_| b.master.is_none())
    }
    let guards = behaviors.iter().map(|b| own(b).map_or_else(Guard::any, |a| cx.positive(a))).collect();
    let most = behaviors.iter().map(|b| own(b).map_or(1.0, |a| cx.most(a).clamp(0.0, 1.0))).collect();
    let budget = std::cell::Cell::new(WORK_BUDGET);
    let l = Layer { behaviors, inhibitions, constant, roles, guards, most, budget };
    never_wins(diags, &l, layer_ast);
    let mut desired = l.base();
    for (a, actuator) in actuators.iter().enumerate() {
        let writers: Vec<(usize, &TargetDef)> = behaviors
            .iter()
            .enumerate()
            .filter(|(_, b)| b.master.is_none())
            .filter_map(|(j, b)| b.targets.iter().find(|t| t.actuator.index() == a).map(|t| (j, t)))
            .collect();
        if writers.len() < 2 || writers.len() > MAX_WRITERS {
            continue;
        }
        match &actuator.kind {
            ActuatorKind::Continuous { .. } => overshoot(env, diags, &l, actuator, &writers, &mut desired),
            ActuatorKind::Discrete { .. } => tie(diags, &l, actuator, &writers, &mut desired),
        }
    }
}

/// W0505: a behavior that a constant, fully active behavior inhibits.
fn never_wins(diags: &mut Diagnostics, l: &Layer<'_>, layer_ast: &ast::Layer) {
    let name_span = |b: &BehaviorDef| {
        let decl = layer_ast.decls.iter().find_map(|d| match d {
            ast::Decl::Behavior(x) if x.name.name == b.name => Some(x.name.span),
            _ => None,
        });
        decl.unwrap_or(b.span)
    };
    let full = |k: &BehaviorId| l.constant[k.index()].is_some_and(|c| c >= 1.0);
    // Per statement, its first fully active inhibitor (for a chain: the first such member).
    let group_full: Vec<Option<&BehaviorId>> =
        l.inhibitions.groups.iter().map(|g| g.inhibitors.iter().find(|k| full(k))).collect();
    let chain_full: Vec<Option<(usize, &BehaviorId)>> =
        l.inhibitions.chains.iter().map(|c| c.iter().enumerate().find(|(_, k)| full(k))).collect();
    for (j, b) in l.behaviors.iter().enumerate() {
        // A constant 0 is W0503 already.
        if l.constant[j] == Some(0.0) {
            continue;
        }
        let silencer = l.roles[j].iter().find_map(|role| match *role {
            Role::Target(g) => group_full[g],
            Role::Chain(c, p) => chain_full[c].filter(|(at, _)| *at < p).map(|(_, k)| k),
            Role::Inhibitor(_) => None,
        });
        let Some(k) = silencer else { continue };
        let k = &l.behaviors[k.index()];
        diags.push(
            Diagnostic::warning(
                Code::NeverWins,
                format!("behavior `{}` can never act: `{}` inhibits it and is always fully active", b.name, k.name),
                name_span(b),
                "never active",
            )
            .with_label(k.activation.as_ref().map_or(k.span, |a| a.span), format!("`{}` always wants 1", k.name))
            .with_note(format!(
                "the final activation of `{}` is at most 1 − (the desired activation of `{}`) = 0, whether or not `{}` \
                 is itself inhibited",
                b.name, k.name, k.name
            ))
            .with_help(format!(
                "give `{}` an activation that can fall below 1, or drop the inhibition (or `{}`)",
                k.name, b.name
            )),
        );
    }
}

/// W0504: unrelated writers whose gains times activations sum above 1 in one scenario.
fn overshoot(
    env: &Env,
    diags: &mut Diagnostics,
    l: &Layer<'_>,
    actuator: &ActuatorDef,
    writers: &[(usize, &TargetDef)],
    desired: &mut [f64],
) {
    // Gains known at compile time; the others count as 0.
    let gains: Vec<(usize, f64, Span)> =
        writers.iter().filter_map(|(j, t)| Some((*j, consts::eval_real(t.tau.as_ref()?, env)?, t.span))).collect();
    let free: Vec<(usize, f64)> =
        gains.iter().filter(|(j, _, _)| l.constant[*j].is_none()).map(|(j, tau, _)| (*j, tau * l.most[*j])).collect();
    let chosen: Vec<(usize, f64)> = strongest_set(l, free).into_iter().map(|j| (j, 1.0)).collect();
    let mut active: Vec<(usize, f64, f64, Span)> = l.scenario(&chosen, desired, |desired| {
        let alphas = gains.iter().map(|&(j, tau, span)| (j, tau, l.final_activation(j, desired), span));
        alphas.filter(|a| a.2 > 0.0).collect()
    });
    let sum: f64 = active.iter().map(|(_, tau, alpha, _)| tau * alpha).sum();
    if sum <= 1.0 + 1e-9 || active.len() < 2 {
        return;
    }
    active.sort_by_key(|a| a.0);
    let name = |j: usize| l.behaviors[j].name.as_str();
    let list = active.iter().map(|a| format!("`{}`", name(a.0))).collect::<Vec<_>>().join(", ");
    let terms = active.iter().map(|(_, tau, alpha, _)| format!("{}·{}", show(*tau), show(*alpha))).collect::<Vec<_>>();
    let total = show(sum);
    let mut d = Diagnostic::warning(
        Code::GainsOvershoot,
        format!("actuator `{}` can overshoot: {list} can act together with gains that sum to {total}", actuator.name),
        actuator.span,
        format!("Σ τ·α = {} = {total} > 1", terms.join(" + ")),
    );
    for (j, tau, alpha, span) in &active {
        d = d.with_label(*span, format!("`{}` writes it with τ = {} at α = {}", name(*j), show(*tau), show(*alpha)));
    }
    diags.push(
        d.with_note(
            "each step moves the actuator by Σ τ·α·(target − previous value): above 1 it moves past the targets \
             (and above 2 it oscillates)",
        )
        .with_note(ASSUMED)
        .with_help("let one inhibit the others (`priority A > B;`), or lower the gains so that they sum to at most 1"),
    );
}

/// What W0504 and W0506 assume, as their notes say it.
const ASSUMED: &str = "assumed: activations that are not constant can all reach their largest value at the same step, \
                       unless one behavior inhibits the other or their conditions exclude each other";

/// A number for a message: at most three decimals, no trailing zeros (`1.48`, `2`).
fn show(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Search nodes for [`strongest_set`]; beyond them the best set found so far is taken.
const SEARCH_BUDGET: usize = 1 << 16;

/// The writers among `free` (behavior, gain times its largest activation) with the largest sum
/// that do not exclude each other: branch and bound over the writers by decreasing gain, within [`SEARCH_BUDGET`].
fn strongest_set(l: &Layer<'_>, mut free: Vec<(usize, f64)>) -> Vec<usize> {
    free.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    // rest[i]: the sum of the gains from i on, the bound of what a branch can still add.
    let mut rest = vec![0.0; free.len() + 1];
    for i in (0..free.len()).rev() {
        rest[i] = rest[i + 1] + free[i].1;
    }
    struct Search<'s> {
        free: &'s [(usize, f64)],
        rest: &'s [f64],
        chosen: Vec<usize>,
        best: (f64, Vec<usize>),
        budget: usize,
    }
    fn go(s: &mut Search<'_>, l: &Layer<'_>, i: usize, sum: f64) {
        if sum > s.best.0 {
            s.best = (sum, s.chosen.clone());
        }
        if i == s.free.len() || s.budget == 0 || sum + s.rest[i] <= s.best.0 {
            return;
        }
        s.budget -= 1;
        let (j, gain) = s.free[i];
        if s.chosen.iter().all(|&k| !l.exclude(k, j)) {
            s.chosen.push(j);
            go(s, l, i + 1, sum + gain);
            s.chosen.pop();
        }
        go(s, l, i + 1, sum);
    }
    let mut search =
        Search { free: &free, rest: &rest, chosen: Vec::new(), best: (0.0, Vec::new()), budget: SEARCH_BUDGET };
    go(&mut search, l, 0, 0.0);
    search.best.1
}

/// W0506: two unrelated writers of a discrete actuator that can tie as its strongest writers.
fn tie(
    diags: &mut Diagnostics,
    l: &Layer<'_>,
    actuator: &ActuatorDef,
    writers: &[(usize, &TargetDef)],
    desired: &mut [f64],
) {
    for (x, &(i, ti)) in writers.iter().enumerate() {
        for &(j, tj) in &writers[x + 1..] {
            if l.exclude(i, j) {
                continue;
            }
            // The value both can have: a constant's, or the smaller of the two largest.
            let at = |k: usize| l.constant[k].map_or((l.most[k], false), |c| (c, true));
            let ((vi, ci), (vj, cj)) = (at(i), at(j));
            let both = match (ci, cj) {
                (true, true) if vi != vj => continue,
                (true, false) if vj < vi => continue,
                (false, true) if vi < vj => continue,
                (true, _) => vi,
                (_, true) => vj,
                _ => vi.min(vj),
            };
            let (ai, aj, strongest) = l.scenario(&[(i, both), (j, both)], desired, |desired| {
                let strongest = writers.iter().map(|(k, _)| l.final_activation(*k, desired)).fold(0.0, f64::max);
                (l.final_activation(i, desired), l.final_activation(j, desired), strongest)
            });
            if ai != aj || ai < 0.5 || ai < strongest {
                continue;
            }
            let (bi, bj) = (&l.behaviors[i].name, &l.behaviors[j].name);
            diags.push(
                Diagnostic::warning(
                    Code::DiscreteTie,
                    format!("`{bi}` and `{bj}` can write discrete actuator `{}` with the same activation", actuator.name),
                    actuator.span,
                    format!("both at α = {}: `{bi}` wins because it is declared first", show(ai)),
                )
                .with_label(ti.span, format!("`{bi}` writes it"))
                .with_label(tj.span, format!("`{bj}` writes it"))
                .with_note("a discrete actuator takes the target of its strongest writer; a tie goes to the writer declared first")
                .with_note(ASSUMED)
                .with_help(format!("say which one wins: `priority {bi} > {bj};` (or `{bj} > {bi}`)")),
            );
            return;
        }
    }
}
