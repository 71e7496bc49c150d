//! Every team of the build, interpreted from its `.nbh` files behind the robot interface, gives
//! the compiled team's outputs and trace rows bit for bit over thousands of ticks of seeded
//! random inputs.

mod common;

use common::{Stimulus, output_words, program_dir};
use nbh_interp::{InterfaceProgram, Source, load};
use nbh_runtime::robot::{Inputs, Outputs};
use nbh_runtime::trace::{TraceLayout, TraceRecorder, TraceTable};

const TICKS: u64 = 4000;

#[test]
fn every_team_interpreted_matches_its_generated_code_bit_for_bit() {
    assert!(!nbh_behaviors::TEAMS.is_empty());
    for team in nbh_behaviors::TEAMS {
        let source = Source { paths: vec![program_dir(team.name)], program: None };
        let loaded = load(&source, nbh_compiler::diagnostics::Color::Never).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(loaded.program, team.program);
        let mut compiled = (team.new)();
        let mut interpreted = InterfaceProgram::new(loaded.plan.clone()).expect("on the interface");
        use nbh_runtime::program::DynProgram;
        assert_eq!(TraceLayout::from_schema(compiled.schema()), *loaded.plan.trace_layout(), "{}", team.name);
        assert_eq!(compiled.ports(), interpreted.ports(), "{}", team.name);
        let mut want_trace = TraceRecorder::new(compiled.schema(), TICKS).expect("schema");
        let mut got_trace = TraceRecorder::new(interpreted.schema(), TICKS).expect("schema");
        let mut stimulus = Stimulus::new(0x5eed ^ team.name.len() as u64);
        let mut inputs = Inputs::default();
        let (mut want, mut got) = (Outputs::default(), Outputs::default());
        for tick in 0..TICKS {
            stimulus.next(&mut inputs);
            compiled.step(&inputs, &mut want, Some(&mut want_trace));
            interpreted.step(&inputs, &mut got, Some(&mut got_trace));
            assert_eq!(output_words(&want), output_words(&got), "{}: outputs at tick {tick}", team.name);
        }
        assert_eq!(compiled.faults(), interpreted.faults(), "{}", team.name);
        assert_eq!(compiled.tick(), interpreted.tick());
        // The inputs reach the behaviors: most of them act at some point.
        let (mut behaviors, mut acted) = (0, 0);
        let mut idle = Vec::new();
        for l in 0..want_trace.layer_count() {
            for c in 0..want_trace.column_count(l) {
                let (name, kind) = want_trace.column(l, c);
                if kind == nbh_runtime::trace::ColumnKind::Activation {
                    behaviors += 1;
                    if (0..want_trace.row_count(l)).any(|r| want_trace.row_at(l, r).1[c] > 0.0) {
                        acted += 1;
                    } else {
                        idle.push(format!("{}/{name}", want_trace.layer_path(l)));
                    }
                }
            }
        }
        eprintln!("{}: {acted} of {behaviors} behaviors acted; never: {idle:?}", team.name);
        assert!(acted * 10 >= behaviors * 9, "{}: only {acted} of {behaviors} behaviors acted: {idle:?}", team.name);
        for l in 0..want_trace.layer_count() {
            assert_eq!(want_trace.row_count(l), got_trace.row_count(l), "{} layer {l}", team.name);
            for r in 0..want_trace.row_count(l) {
                let (wt, wv) = want_trace.row_at(l, r);
                let (gt, gv) = got_trace.row_at(l, r);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!((wt, bits(wv)), (gt, bits(gv)), "{} layer {} row {r}", team.name, want_trace.layer_path(l));
            }
        }
    }
}
