//! `nbhc graph`: a checked program as a picture of its agent and layer hierarchy.
//!
//! This module builds the model both drawings share: the program's instance tree (root agent,
//! its parts, recursively) as [`AgentBox`]es of [`LayerBox`]es, each layer with its sensors,
//! behaviors and actuators as in the paper's Fig. 5, plus the [`Link`]s between them (mirrors
//! down, aggregates up) and the inhibition edges and master/slave marks of Fig. 9.
//! `build` walks the checked program into it, [`dot`] writes it as Graphviz DOT, [`layout`]
//! places it (with `draw` for the boxes and the legend) and [`svg`] writes the placed scene,
//! without any external program. [`live`] lists each layer instance's inhibition for live views
//! of a running program.
//!
//! Guarantees: the model lists everything in source order (parts, layers, declarations), so
//! the same program gives the same model and byte-identical output; every inhibition edge of
//! the checked program is kept (chains stay expanded, nothing is reduced); leaf instances of
//! one agent repeated at least [`COMPACT_MIN`] times at one depth (the 20 joints) form a
//! [`Group`]: its definition is drawn once and each member as a small chip, with every link
//! still attached to the member it belongs to. Building never panics on a checked program
//! with errors either: what cannot be resolved is left out.

mod build;
pub mod dot;
mod draw;
pub mod eval;
pub mod layout;
pub mod live;
pub mod svg;

use crate::hir::Hir;
use crate::span::SourceMap;
use build::{Builder, heights};

/// Leaf instances of one agent at one depth are drawn compactly from this many on.
pub const COMPACT_MIN: usize = 3;

/// The picture of one program (or of the agent definitions when there is no program).
#[derive(Clone, Debug)]
pub struct Graph {
    /// `program KidSize` or `agent definitions`.
    pub title: String,
    /// A second title line: base period, instance counts.
    pub subtitle: String,
    /// Every box, parents before children (depth-first, parts in source order).
    pub agents: Vec<AgentBox>,
    /// Repeated leaf instances drawn as chips under one shared definition.
    pub groups: Vec<Group>,
    /// Mirror and aggregate links, in the order of the sensors they feed.
    pub links: Vec<Link>,
    /// Master behavior → slave behavior, per instance.
    pub masters: Vec<MasterLink>,
}

/// One agent instance (or, without a program, one agent definition).
#[derive(Clone, Debug)]
pub struct AgentBox {
    /// Dotted instance path (`team.player.trunk`) or the agent's name; unique in the graph.
    pub path: String,
    /// `trunk: Trunk`, or `agent Leg` for a definition.
    pub title: String,
    /// `id = 18` per argument, or `side: Side` per parameter of a definition.
    pub args: Vec<String>,
    /// 0 for the root; each part is one deeper.
    pub depth: usize,
    pub parent: Option<usize>,
    pub children: Vec<usize>,
    /// Bottom to top, as declared.
    pub layers: Vec<LayerBox>,
    /// `Some(g)` when this instance is drawn as a chip of [`Graph::groups`]`[g]`.
    pub group: Option<usize>,
    /// Bound hardware ports, `in servo[18]`, `out goal[18]`, for chips.
    pub ports: Vec<String>,
    /// What the parent feeds this instance's top layer: `target ← waist`, per mirror.
    pub mirrors: Vec<String>,
    /// Without a program: the parts this definition declares, `waist: Joint`.
    pub parts: Vec<String>,
}

/// Leaf instances of one agent at one depth, drawn as chips next to one template box.
#[derive(Clone, Debug)]
pub struct Group {
    pub agent: String,
    pub depth: usize,
    pub members: Vec<usize>,
    /// Index in [`Graph::agents`] of the definition's box (symbolic ports, `servo[id]`),
    /// drawn once in the group's band; it has no parent.
    pub template: usize,
}

/// One layer: the three columns of Fig. 5 and its period.
#[derive(Clone, Debug)]
pub struct LayerBox {
    pub name: String,
    pub period_us: u64,
    pub sensors: Vec<Sensor>,
    pub behaviors: Vec<Behavior>,
    pub actuators: Vec<Actuator>,
    /// `(inhibitor, inhibited)` indices into `behaviors`, every edge after chain expansion.
    pub inhibitions: Vec<(usize, usize)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SensorKind {
    /// Read from a hardware port.
    Input,
    /// Computed with `mean`, `any`, ... from sensors of the layer below.
    Aggregated,
    /// The held value of an actuator of the layer above.
    Mirror,
    /// An expression over the layer's other sensors.
    Derived,
}

#[derive(Clone, Debug)]
pub struct Sensor {
    pub name: String,
    pub ty: String,
    pub kind: SensorKind,
    /// `in servo[18]`, `any(waist.hot)`, `mirrors gait`; for derived sensors `act phase` when
    /// computed in the top-down pass, else empty.
    pub detail: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuatorKind {
    Continuous,
    Discrete,
}

#[derive(Clone, Debug)]
pub struct Actuator {
    pub name: String,
    pub ty: String,
    pub kind: ActuatorKind,
    /// `τ 0.3`, `discrete`, `discrete, hold`.
    pub detail: String,
    /// The bound hardware port, `goal[18]`.
    pub output: Option<String>,
}

#[derive(Clone, Debug)]
pub struct Behavior {
    pub name: String,
    /// For slaves: the master, `trunk.Walk`.
    pub follows: Option<String>,
    /// How many slave behaviors follow this one.
    pub slaves: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Column {
    Sensor,
    Behavior,
    Actuator,
}

/// One row of one layer of one box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Port {
    pub agent: usize,
    pub layer: usize,
    pub column: Column,
    pub row: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LinkKind {
    /// Actuator of the layer above → mirror sensor (drawn dashed).
    Mirror,
    /// Sensor of the layer below → aggregated sensor.
    Aggregate,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Link {
    pub kind: LinkKind,
    pub from: Port,
    pub to: Port,
    /// `mean`, `any`, ... for aggregates.
    pub op: Option<&'static str>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MasterLink {
    pub master: Port,
    pub slave: Port,
}

/// Why a graph cannot be drawn: the caller picked something that does not exist.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum GraphError {
    /// `--program NAME` names no program; `known` lists the programs there are.
    UnknownProgram { name: String, known: Vec<String> },
    /// Several programs and none picked.
    SeveralPrograms { known: Vec<String> },
}

impl std::fmt::Display for GraphError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GraphError::UnknownProgram { name, known } if known.is_empty() => {
                write!(f, "there is no program `{name}`: these files declare no program")
            }
            GraphError::UnknownProgram { name, known } => {
                write!(f, "there is no program `{name}`; the programs are: {}", known.join(", "))
            }
            GraphError::SeveralPrograms { known } => {
                write!(f, "the files declare several programs ({}); pick one with --program NAME", known.join(", "))
            }
        }
    }
}

impl std::error::Error for GraphError {}

impl Graph {
    /// The graph the command line draws: the program named `program`, else the only program,
    /// else (no program at all) the agent definitions.
    pub fn select(hir: &Hir, sources: &SourceMap, program: Option<&str>) -> Result<Graph, GraphError> {
        let known: Vec<String> = hir.programs.iter().map(|p| p.name.clone()).collect();
        match program {
            Some(name) => match hir.programs.iter().position(|p| p.name == name) {
                Some(i) => Ok(Graph::program(hir, sources, i)),
                None => Err(GraphError::UnknownProgram { name: name.to_string(), known }),
            },
            None => match hir.programs.len() {
                0 => Ok(Graph::definitions(hir, sources)),
                1 => Ok(Graph::program(hir, sources, 0)),
                _ => Err(GraphError::SeveralPrograms { known }),
            },
        }
    }

    /// The instance tree of `hir.programs[index]` (an empty graph for an index out of range).
    pub fn program(hir: &Hir, sources: &SourceMap, index: usize) -> Graph {
        let mut b =
            Builder { hir, sources, agents: Vec::new(), links: Vec::new(), masters: Vec::new(), parts: Vec::new() };
        let Some(program) = hir.programs.get(index) else {
            return b.finish(format!("program #{index}"), String::new(), Vec::new());
        };
        b.instance(&program.root, &[], None, 0);
        b.resolve_links();
        let leaves = b.agents.iter().filter(|a| a.children.is_empty()).count();
        let count = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
        let subtitle = format!(
            "base period {} · {}, {}",
            show_period(program.base_period_us),
            count(b.agents.len(), "agent instance", "agent instances"),
            count(leaves, "leaf", "leaves")
        );
        let groups = b.compact();
        b.finish(format!("program {}", program.name), subtitle, groups)
    }

    /// Every agent definition as its own box (parameters symbolic), no links between agents.
    pub fn definitions(hir: &Hir, sources: &SourceMap) -> Graph {
        let mut b =
            Builder { hir, sources, agents: Vec::new(), links: Vec::new(), masters: Vec::new(), parts: Vec::new() };
        let heights = heights(hir);
        // Agents using others above the agents they use, as in Fig. 9; then source order.
        let mut order: Vec<usize> = (0..hir.agents.len()).collect();
        let top = heights.iter().copied().max().unwrap_or(0);
        order.sort_by_key(|&i| (top - heights[i], i));
        for i in order {
            let idx = b.definition(i, top - heights[i]);
            b.links_inside(idx, i, None);
        }
        let subtitle =
            format!("{} agents, no program: parts are listed, links between agents need a program", hir.agents.len());
        b.finish("agent definitions".to_string(), subtitle, Vec::new())
    }
}

/// `24 ms · 41.7 Hz`.
pub fn show_period(us: u64) -> String {
    let ms = if us.is_multiple_of(1000) { format!("{} ms", us / 1000) } else { format!("{} ms", us as f64 / 1000.0) };
    if us == 0 { ms } else { format!("{ms} · {:.1} Hz", 1e6 / us as f64) }
}
