//! The inhibition graph of a layer: `inhibit` edges and `priority` chains.
//!
//! Guarantees: chains are expanded to all transitive edges (`A > B > C` gives A→B, A→C, B→C),
//! because the inhibition rule uses the inhibitors' desired activations and C must not act
//! while A is fully active; the returned edges are deduplicated, sorted and acyclic. Every
//! cycle (self-inhibition included) is reported once per strongly connected component, with
//! every edge of one shortest concrete cycle and the source span each edge came from.

use std::collections::{BTreeMap, VecDeque};

use crate::diagnostics::{Code, Diagnostic, Diagnostics};
use crate::hir::{BehaviorDef, BehaviorId, Inhibition};
use crate::parse::ast;
use crate::span::Span;
use crate::suggest;

/// Where an edge was written: the statement (or the part of the chain) and how to say it.
#[derive(Clone)]
struct Origin {
    span: Span,
    from_chain: bool,
}

pub fn check(
    diags: &mut Diagnostics,
    layer: &ast::Layer,
    decls: &[&ast::Decl],
    names: &BTreeMap<String, BehaviorId>,
    behaviors: &[BehaviorDef],
) -> Vec<Inhibition> {
    let mut edges: BTreeMap<(BehaviorId, BehaviorId), Origin> = BTreeMap::new();
    let resolve = |id: &ast::Ident, diags: &mut Diagnostics| -> Option<BehaviorId> {
        match names.get(&id.name) {
            Some(b) => Some(*b),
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
    for decl in decls {
        match decl {
            ast::Decl::Inhibit(inh) => {
                let targets: Vec<_> = inh.targets.iter().map(|t| resolve(t, diags)).collect();
                let by: Vec<_> = inh.by.iter().map(|b| resolve(b, diags)).collect();
                for k in by.iter().flatten() {
                    for j in targets.iter().flatten() {
                        edges.entry((*k, *j)).or_insert(Origin { span: inh.span, from_chain: false });
                    }
                }
            }
            ast::Decl::Priority(p) => {
                let ids: Vec<_> = p.chain.iter().map(|c| resolve(c, diags)).collect();
                for (i, hi) in ids.iter().enumerate() {
                    for (j, lo) in ids.iter().enumerate().skip(i + 1) {
                        if let (Some(hi), Some(lo)) = (hi, lo) {
                            let span = p.chain[i].span.to(p.chain[j].span);
                            edges.entry((*hi, *lo)).or_insert(Origin { span, from_chain: true });
                        }
                    }
                }
            }
            _ => {}
        }
    }
    for ((k, j), origin) in &edges {
        let target = &behaviors[j.index()];
        if target.master.is_some() {
            diags.push(
                Diagnostic::error(
                    Code::SlaveWithActivation,
                    format!("slave behavior `{}` cannot be inhibited", target.name),
                    origin.span,
                    format!("`{}` inhibits a slave here", behaviors[k.index()].name),
                )
                .with_note("a slave takes the final activation of its master; inhibit the master instead")
                .with_help("remove this edge"),
            );
        }
    }
    report_cycles(diags, layer, &edges, behaviors);
    edges.into_keys().map(|(inhibitor, target)| Inhibition { inhibitor, target }).collect()
}

fn report_cycles(
    diags: &mut Diagnostics,
    layer: &ast::Layer,
    edges: &BTreeMap<(BehaviorId, BehaviorId), Origin>,
    behaviors: &[BehaviorDef],
) {
    let n = behaviors.len();
    let mut adjacency = vec![Vec::new(); n];
    for (k, j) in edges.keys() {
        adjacency[k.index()].push(j.index());
    }
    for component in strongly_connected(&adjacency) {
        let start = component[0];
        let is_cycle = component.len() > 1 || adjacency[start].contains(&start);
        if !is_cycle {
            continue;
        }
        let cycle = shortest_cycle(&adjacency, &component, start);
        let name = |i: usize| behaviors[i].name.as_str();
        let mut cycle_edges: Vec<(usize, usize, &Origin)> = cycle
            .windows(2)
            .map(|w| (w[0], w[1], &edges[&(BehaviorId(w[0] as u32), BehaviorId(w[1] as u32))]))
            .collect();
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
            if pk == pj { describe(pk, pj, po) } else { format!("{}, closing the cycle", describe(pk, pj, po)) };
        let mut d = Diagnostic::error(Code::InhibitionCycle, message, po.span, closing);
        for (k, j, o) in cycle_edges {
            d = d.with_label(o.span, describe(k, j, o));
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
}
