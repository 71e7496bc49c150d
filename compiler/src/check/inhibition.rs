//! The inhibition graph of a layer: `inhibit` statements and `priority` chains.
//!
//! Guarantees: the result ([`Inhibitions`]) keeps the statements as written, with resolved names,
//! so it is linear in the source; a chain `A > B > C` means every transitive pair (A→B, A→C,
//! B→C), because the inhibition rule uses the inhibitors' desired activations and C must not act
//! while A is fully active, but the pairs are never built: codegen combines them with a running
//! maximum ([`Inhibitions::plan`]). Every cycle of the expanded graph (self-inhibition included) is
//! reported once per strongly connected component, with every edge of one shortest concrete
//! cycle and the source span each edge came from (the first statement that implies it), found
//! on a graph of the statements' size: chains as edges between neighbours, each `inhibit`
//! statement as one node between its inhibitors and its targets, and a breadth-first search that
//! jumps along chains and statements the way the expanded edges would. A slave that is inhibited
//! is E0410, once per statement.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::{BehaviorDef, BehaviorId, InhibitGroup, Inhibitions};
use crate::parse::ast;
use crate::span::Span;
use crate::suggest;

/// One statement with its resolved names (unknown names are reported and left out).
enum Statement {
    /// `inhibit targets by inhibitors;`
    Group { span: Span, targets: Vec<usize>, inhibitors: Vec<usize> },
    /// `priority a > b > ...;` with the span of each name.
    Chain { members: Vec<(usize, Span)> },
}

/// Where a behavior occurs in a statement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Role {
    Target,
    Inhibitor,
    /// Position in a chain.
    At(usize),
}

/// Where an edge was written: the statement (or the part of the chain) and how to say it.
#[derive(Clone, Debug, PartialEq)]
struct Origin {
    span: Span,
    from_chain: bool,
}

pub fn check(
    diags: &mut Diagnostics,
    layer: &ast::Layer,
    decls: &[&ast::Decl],
    names: &BTreeMap<String, BehaviorId>,
    broken: &BTreeSet<String>,
    behaviors: &[BehaviorDef],
) -> Inhibitions {
    let resolve = |id: &ast::Ident, diags: &mut Diagnostics| -> Option<usize> {
        match names.get(&id.name) {
            Some(b) => Some(b.index()),
            // A behavior whose declaration failed to parse (reported).
            None if broken.contains(&id.name) => None,
            None => {
                let mut d = Diagnostic::error(
                    Code::UnknownBehavior,
                    format!("no behavior `{}` in layer `{}`", id.name, layer.name.name),
                    id.span,
                    "unknown behavior",
                );
                d = match suggest::help(&id.name, names.keys().map(String::as_str)) {
                    Some(h) => d.with_help(h),
                    None => d.with_help("inhibition relates behaviors of the same layer"),
                };
                diags.push(d);
                None
            }
        }
    };
    let mut statements = Vec::new();
    for decl in decls {
        match decl {
            ast::Decl::Inhibit(inh) => {
                let targets: Vec<usize> = inh.targets.iter().filter_map(|t| resolve(t, diags)).collect();
                let inhibitors: Vec<usize> = inh.by.iter().filter_map(|b| resolve(b, diags)).collect();
                statements.push(Statement::Group { span: inh.span, targets, inhibitors });
            }
            ast::Decl::Priority(p) => {
                let members = p.chain.iter().filter_map(|c| Some((resolve(c, diags)?, c.span))).collect();
                statements.push(Statement::Chain { members });
            }
            _ => {}
        }
    }
    report_inhibited_slaves(diags, &statements, behaviors);
    report_cycles(diags, layer, &statements, behaviors);
    let id = |i: &usize| BehaviorId(*i as u32);
    let mut out = Inhibitions::default();
    for st in statements {
        match st {
            Statement::Group { targets, inhibitors, .. } if !targets.is_empty() && !inhibitors.is_empty() => {
                out.groups.push(InhibitGroup {
                    targets: targets.iter().map(id).collect(),
                    inhibitors: inhibitors.iter().map(id).collect(),
                });
            }
            Statement::Chain { members } if members.len() > 1 => {
                out.chains.push(members.iter().map(|(b, _)| id(b)).collect());
            }
            _ => {}
        }
    }
    out
}

/// E0410 for every statement that inhibits a slave, once per statement and slave.
fn report_inhibited_slaves(diags: &mut Diagnostics, statements: &[Statement], behaviors: &[BehaviorDef]) {
    let name = |i: usize| behaviors[i].name.as_str();
    let is_slave = |i: usize| behaviors[i].master.is_some();
    let mut report = |slave: usize, span: Span, label: String| {
        diags.push(
            Diagnostic::error(
                Code::SlaveWithActivation,
                format!("slave behavior `{}` cannot be inhibited", name(slave)),
                span,
                label,
            )
            .with_note("a slave takes the final activation of its master; inhibit the master instead")
            .with_help("remove this edge"),
        );
    };
    for st in statements {
        match st {
            Statement::Group { span, targets, inhibitors } => {
                let Some(&first) = inhibitors.first() else { continue };
                let by = match inhibitors.len() {
                    1 => format!("`{}` inhibits", name(first)),
                    n => format!("`{}` and {} more inhibit", name(first), n - 1),
                };
                for &t in targets.iter().filter(|t| is_slave(**t)) {
                    report(t, *span, format!("{by} a slave here"));
                }
            }
            Statement::Chain { members } => {
                for pair in members.windows(2) {
                    let ((above, from), (slave, to)) = (pair[0], pair[1]);
                    if is_slave(slave) {
                        report(slave, from.to(to), format!("`{}` inhibits a slave here", name(above)));
                    }
                }
            }
        }
    }
}

/// The statements as a graph of their own size, with what the searches need.
struct Graph<'a> {
    statements: &'a [Statement],
    /// Behaviors `0..n`, then one node per group statement (between inhibitors and targets).
    adjacency: Vec<Vec<usize>>,
    /// Per behavior, its occurrences `(statement, role)` in source order.
    occurrences: Vec<Vec<(usize, Role)>>,
    /// Behaviors with an edge to themselves: twice in one chain, or inhibitor and target of one
    /// statement.
    self_loop: Vec<bool>,
}

impl<'a> Graph<'a> {
    fn new(statements: &'a [Statement], n: usize) -> Self {
        let mut adjacency = vec![Vec::new(); n];
        let mut occurrences = vec![Vec::new(); n];
        let mut self_loop = vec![false; n];
        for (s, st) in statements.iter().enumerate() {
            match st {
                Statement::Group { targets, inhibitors, .. } => {
                    let node = adjacency.len();
                    adjacency.push(targets.clone());
                    for &k in inhibitors {
                        adjacency[k].push(node);
                        occurrences[k].push((s, Role::Inhibitor));
                    }
                    let by: BTreeSet<usize> = inhibitors.iter().copied().collect();
                    for &t in targets {
                        occurrences[t].push((s, Role::Target));
                        self_loop[t] |= by.contains(&t);
                    }
                }
                Statement::Chain { members } => {
                    let mut seen = BTreeSet::new();
                    for (p, &(b, _)) in members.iter().enumerate() {
                        occurrences[b].push((s, Role::At(p)));
                        self_loop[b] |= !seen.insert(b);
                        if let Some(&(next, _)) = members.get(p + 1) {
                            adjacency[b].push(next);
                        }
                    }
                }
            }
        }
        for list in &mut occurrences {
            list.sort_unstable();
        }
        Self { statements, adjacency, occurrences, self_loop }
    }

    /// The occurrences of `b` in statement `s`.
    fn roles_in(&self, b: usize, s: usize) -> impl Iterator<Item = Role> + '_ {
        let list = &self.occurrences[b];
        let from = list.partition_point(|(t, _)| *t < s);
        list[from..].iter().take_while(move |(t, _)| *t == s).map(|(_, r)| *r)
    }

    /// Where edge `k → j` of the expanded graph was first written.
    fn origin(&self, k: usize, j: usize) -> Origin {
        let mut statements: Vec<usize> = self.occurrences[k].iter().map(|(s, _)| *s).collect();
        statements.dedup();
        for s in statements {
            match &self.statements[s] {
                Statement::Group { span, .. } => {
                    let k_inhibits = self.roles_in(k, s).any(|r| r == Role::Inhibitor);
                    if k_inhibits && self.roles_in(j, s).any(|r| r == Role::Target) {
                        return Origin { span: *span, from_chain: false };
                    }
                }
                Statement::Chain { members } => {
                    let Some(Role::At(i)) = self.roles_in(k, s).next() else { continue };
                    let later = self.roles_in(j, s).find_map(|r| match r {
                        Role::At(p) if p > i => Some(p),
                        _ => None,
                    });
                    if let Some(p) = later {
                        return Origin { span: members[i].1.to(members[p].1), from_chain: true };
                    }
                }
            }
        }
        Origin { span: Span::default(), from_chain: false }
    }

    /// The shortest cycle of the expanded graph through `start` inside `component` (sorted), as
    /// a node path that ends at `start`. Visits nodes in the order a breadth-first search over
    /// the expanded edges (neighbours in increasing order) would, so it finds the same cycle,
    /// but looks only at the component's places in the statements and expands each chain suffix
    /// and each statement once: linear in the component's occurrences.
    fn shortest_cycle(&self, component: &[usize], start: usize) -> Vec<usize> {
        if self.self_loop[start] {
            return vec![start, start];
        }
        // The component's members in each statement: (position, behavior) along chains, sorted,
        // and the targets of groups. Nothing outside the component is ever queued.
        let mut in_chains: BTreeMap<usize, Vec<(usize, usize)>> = BTreeMap::new();
        let mut in_groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for &b in component {
            for &(s, role) in &self.occurrences[b] {
                match role {
                    Role::At(p) => in_chains.entry(s).or_default().push((p, b)),
                    Role::Target => in_groups.entry(s).or_default().push(b),
                    Role::Inhibitor => {}
                }
            }
        }
        for list in in_chains.values_mut() {
            list.sort_unstable();
        }
        let mut parent: BTreeMap<usize, usize> = BTreeMap::new();
        // Per chain, the earliest position expanded so far: the members after it have been
        // found, and the one at it was queued (or is `start`, which must still be found to close
        // the cycle, so a later expansion from before it includes it); per group, whether its
        // targets have been found.
        let mut chain_from: BTreeMap<usize, usize> = BTreeMap::new();
        let mut group_done: BTreeSet<usize> = BTreeSet::new();
        let mut queue = VecDeque::from([start]);
        let mut found = Vec::new();
        while let Some(v) = queue.pop_front() {
            found.clear();
            for &(s, role) in &self.occurrences[v] {
                match role {
                    Role::Inhibitor => {
                        if group_done.insert(s)
                            && let Some(targets) = in_groups.get(&s)
                        {
                            found.extend_from_slice(targets);
                        }
                    }
                    Role::At(p) => {
                        let (Some(list), from) = (in_chains.get(&s), chain_from.entry(s).or_insert(usize::MAX)) else {
                            continue;
                        };
                        if p < *from {
                            let lo = list.partition_point(|(q, _)| *q <= p);
                            let hi = list.partition_point(|(q, _)| *q <= *from);
                            found.extend(list[lo..hi].iter().map(|(_, b)| *b));
                            *from = p;
                        }
                    }
                    Role::Target => {}
                }
            }
            if found.contains(&start) {
                let mut path = vec![v];
                let mut at = v;
                while at != start {
                    match parent.get(&at) {
                        Some(&p) => at = p,
                        None => break,
                    }
                    path.push(at);
                }
                path.reverse();
                path.push(start);
                return path;
            }
            found.sort_unstable();
            found.dedup();
            for &w in &found {
                if !parent.contains_key(&w) && w != start {
                    parent.insert(w, v);
                    queue.push_back(w);
                }
            }
        }
        vec![start, start]
    }
}

/// One shortest cycle of the expanded graph per strongly connected component (in the order of
/// their smallest behavior), through that behavior, as its edges with where they were written.
fn cycles(statements: &[Statement], n: usize) -> Vec<Vec<(usize, usize, Origin)>> {
    let graph = Graph::new(statements, n);
    let mut out = Vec::new();
    for full in strongly_connected(&graph.adjacency) {
        // Statement nodes only connect behaviors; a cycle through one is a cycle of behaviors.
        let component: Vec<usize> = full.iter().copied().filter(|&v| v < n).collect();
        let Some(&start) = component.first() else { continue };
        if full.len() == 1 && !graph.self_loop[start] {
            continue;
        }
        let cycle = graph.shortest_cycle(&component, start);
        out.push(cycle.windows(2).map(|w| (w[0], w[1], graph.origin(w[0], w[1]))).collect());
    }
    out
}

fn report_cycles(diags: &mut Diagnostics, layer: &ast::Layer, statements: &[Statement], behaviors: &[BehaviorDef]) {
    for mut cycle_edges in cycles(statements, behaviors.len()) {
        let name = |i: usize| behaviors[i].name.as_str();
        let cycle: Vec<usize> =
            cycle_edges.iter().map(|(k, _, _)| *k).chain(cycle_edges.last().map(|(_, j, _)| *j)).collect();
        // The edge written last is usually the one that closed the cycle: make it the primary.
        let primary_at = cycle_edges.iter().enumerate().max_by_key(|(_, (_, _, o))| o.span).map_or(0, |(i, _)| i);
        let (pk, pj, po) = cycle_edges.remove(primary_at);
        let describe = |k: usize, j: usize, o: &Origin| {
            if k == j {
                format!("`{}` inhibits itself", name(k))
            } else if o.from_chain {
                format!("`{}` inhibits `{}` (from this chain)", name(k), name(j))
            } else {
                format!("`{}` inhibits `{}`", name(k), name(j))
            }
        };
        let path = cycle.iter().map(|&i| name(i)).collect::<Vec<_>>().join(" → ");
        let message = if pk == pj {
            format!("behavior `{}` inhibits itself in layer `{}`", name(pk), layer.name.name)
        } else {
            format!("inhibition cycle in layer `{}`", layer.name.name)
        };
        let closing =
            if pk == pj { describe(pk, pj, &po) } else { format!("{}, closing the cycle", describe(pk, pj, &po)) };
        let mut d = Diagnostic::error(Code::InhibitionCycle, message, po.span, closing);
        for (k, j, o) in &cycle_edges {
            d = d.with_label(o.span, describe(*k, *j, o));
        }
        d = d
            .with_note(format!("cycle: {path}"))
            .with_help("inhibition encodes priority and must be acyclic; remove one of these edges");
        diags.push(d);
    }
}

/// Tarjan's algorithm without recursion; components come out with their smallest node first.
pub(crate) fn strongly_connected(adjacency: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let n = adjacency.len();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut components = Vec::new();
    let mut next = 0;
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        let mut work = vec![(root, 0usize)];
        while let Some(&mut (v, ref mut child)) = work.last_mut() {
            if *child == 0 && index[v] == usize::MAX {
                index[v] = next;
                low[v] = next;
                next += 1;
                stack.push(v);
                on_stack[v] = true;
            }
            if let Some(&w) = adjacency[v].get(*child) {
                *child += 1;
                if index[w] == usize::MAX {
                    work.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            work.pop();
            if let Some(&(parent, _)) = work.last() {
                low[parent] = low[parent].min(low[v]);
            }
            if low[v] == index[v] {
                let mut component = Vec::new();
                while let Some(w) = stack.pop() {
                    on_stack[w] = false;
                    component.push(w);
                    if w == v {
                        break;
                    }
                }
                component.sort_unstable();
                components.push(component);
            }
        }
    }
    components.sort();
    components
}

/// The shortest cycle through `start` inside `component`, as a node path that ends at `start`.
pub(crate) fn shortest_cycle(adjacency: &[Vec<usize>], component: &[usize], start: usize) -> Vec<usize> {
    if adjacency[start].contains(&start) {
        return vec![start, start];
    }
    let mut parent = BTreeMap::new();
    let mut queue = VecDeque::from([start]);
    while let Some(v) = queue.pop_front() {
        for &w in &adjacency[v] {
            if w == start {
                let mut path = vec![v];
                let mut at = v;
                while at != start {
                    match parent.get(&at) {
                        Some(&p) => at = p,
                        None => break,
                    }
                    path.push(at);
                }
                path.reverse();
                path.push(start);
                return path;
            }
            if component.binary_search(&w).is_ok() && !parent.contains_key(&w) && w != start {
                parent.insert(w, v);
                queue.push_back(w);
            }
        }
    }
    vec![start, start]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_components_and_cycles() {
        // 0 → 1 → 2 → 0, 3 alone, 4 → 4
        let adj = vec![vec![1], vec![2], vec![0], vec![0], vec![4]];
        let comps = strongly_connected(&adj);
        assert!(comps.contains(&vec![0, 1, 2]));
        assert_eq!(shortest_cycle(&adj, &[0, 1, 2], 0), vec![0, 1, 2, 0]);
        assert_eq!(shortest_cycle(&adj, &[4], 4), vec![4, 4]);
    }

    #[test]
    fn shortest_of_two_cycles() {
        // 0 → 1 → 0 and 0 → 2 → 3 → 0
        let adj = vec![vec![2, 1], vec![0], vec![3], vec![0]];
        assert_eq!(shortest_cycle(&adj, &[0, 1, 2, 3], 0), vec![0, 1, 0]);
    }

    /// The cycles as the pairwise expansion finds them: every edge of every statement (the first
    /// statement that implies an edge is its origin), then Tarjan and a breadth-first search on
    /// that quadratic graph.
    fn cycles_pairwise(statements: &[Statement], n: usize) -> Vec<Vec<(usize, usize, Origin)>> {
        let mut edges: BTreeMap<(usize, usize), Origin> = BTreeMap::new();
        for st in statements {
            match st {
                Statement::Group { span, targets, inhibitors } => {
                    for &k in inhibitors {
                        for &j in targets {
                            edges.entry((k, j)).or_insert(Origin { span: *span, from_chain: false });
                        }
                    }
                }
                Statement::Chain { members } => {
                    for (i, (hi, from)) in members.iter().enumerate() {
                        for (lo, to) in &members[i + 1..] {
                            edges.entry((*hi, *lo)).or_insert(Origin { span: from.to(*to), from_chain: true });
                        }
                    }
                }
            }
        }
        let mut adjacency = vec![Vec::new(); n];
        for (k, j) in edges.keys() {
            adjacency[*k].push(*j);
        }
        let mut out = Vec::new();
        for component in strongly_connected(&adjacency) {
            let start = component[0];
            if component.len() == 1 && !adjacency[start].contains(&start) {
                continue;
            }
            let cycle = shortest_cycle(&adjacency, &component, start);
            out.push(cycle.windows(2).map(|w| (w[0], w[1], edges[&(w[0], w[1])].clone())).collect());
        }
        out
    }

    #[test]
    fn cycles_are_those_of_the_pairwise_expansion() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = |bound: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % bound as u64) as usize
        };
        let mut with_cycles = 0;
        for case in 0..20_000 {
            let n = 1 + next(9);
            let mut offset = 0;
            let mut span = || {
                offset += 3;
                Span::new(crate::span::FileId(0), offset, offset + 2)
            };
            let statements: Vec<Statement> = (0..1 + next(6))
                .map(|_| {
                    if next(3) == 0 {
                        let targets = (0..1 + next(3)).map(|_| next(n)).collect();
                        let inhibitors = (0..1 + next(3)).map(|_| next(n)).collect();
                        Statement::Group { span: span(), targets, inhibitors }
                    } else {
                        Statement::Chain { members: (0..2 + next(5)).map(|_| (next(n), span())).collect() }
                    }
                })
                .collect();
            let want = cycles_pairwise(&statements, n);
            with_cycles += usize::from(!want.is_empty());
            assert_eq!(cycles(&statements, n), want, "case {case}");
        }
        assert!(with_cycles > 5_000, "the random cases exercise cycles: {with_cycles}");
    }
}
