//! `nbhc graph` speed: model, DOT and SVG (layout included) of the full robot (27 instances)
//! and of a synthetic chain of 1,000 agents (10,000 behaviors). The input is checked once,
//! outside the measurement. Run: `cargo bench -p nbh-compiler --bench graph`; criterion prints
//! the median of each.

use criterion::{Criterion, criterion_group, criterion_main};
use nbh_compiler::graph::{Graph, dot, layout, svg};

fn bench(c: &mut Criterion) {
    let robot = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ui/valid/full_robot.nbh"))
        .expect("full_robot.nbh is part of the repository");
    let synthetic = nbh_compiler::synth::program(10_000);
    for (name, text) in [("full_robot", robot.as_str()), ("synthetic_10k", synthetic.as_str())] {
        let checked = nbh_compiler::check_sources(&[("bench.nbh", text)]);
        assert!(!checked.has_errors(), "{name} must check clean");
        let graph = Graph::select(&checked.hir, &checked.sources, None).expect("one program");
        c.bench_function(&format!("graph_model/{name}"), |b| {
            b.iter(|| Graph::select(&checked.hir, &checked.sources, None).map(|g| g.agents.len()))
        });
        c.bench_function(&format!("graph_dot/{name}"), |b| b.iter(|| dot::render(&graph).len()));
        c.bench_function(&format!("graph_svg/{name}"), |b| b.iter(|| svg::render(&layout::layout(&graph)).len()));
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
