//! The differential test of the interpreter: every shipped program and every codegen case runs
//! through its generated code and through the interpreter on the same seeded random inputs for
//! thousands of ticks; every output word and every trace value must be the same bits.

use std::path::PathBuf;

use nbh_interp::inputs::input_scalars;
use nbh_interp::layout::Scalar;
use nbh_interp::{Machine, Source, load};
use nbh_interp_differential::CASES;
use nbh_runtime::trace::{TraceLayout, TraceRecorder, TraceTable};

const TICKS: u64 = 3000;

/// splitmix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

/// A random value for a scalar: mostly ordinary numbers, sometimes edges (±0, ±1, large, tiny,
/// and rarely NaN and ±∞, which the actuator guard must hold back alike).
fn random_word(rng: &mut Rng, scalar: Scalar) -> u64 {
    match scalar {
        Scalar::Real => {
            let pick = rng.unit();
            let v = if pick < 0.7 {
                rng.unit() * 6.0 - 3.0
            } else if pick < 0.8 {
                rng.unit() * 0.2 - 0.1
            } else if pick < 0.9 {
                [0.0, -0.0, 1.0, -1.0, 0.5, 80.0][rng.below(6) as usize]
            } else if pick < 0.99 {
                (rng.unit() * 2.0 - 1.0) * 1000.0
            } else {
                [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.below(3) as usize]
            };
            v.to_bits()
        }
        Scalar::Int => (rng.below(30) as i64 - 4) as u64,
        Scalar::Bool => rng.below(2),
        Scalar::Enum(n) => rng.below(u64::from(n)),
    }
}

#[test]
fn every_program_and_codegen_case_runs_bit_for_bit_like_its_generated_code() {
    assert!(CASES.len() >= 15, "the glue lists {} programs", CASES.len());
    let mut units = std::collections::BTreeSet::new();
    for (c, case) in CASES.iter().enumerate() {
        units.insert(case.unit);
        let what = format!("{} ({})", case.unit, case.program);
        let source =
            Source { paths: case.roots.iter().map(PathBuf::from).collect(), program: Some(case.program.into()) };
        let loaded = load(&source, nbh_compiler::diagnostics::Color::Never).unwrap_or_else(|e| panic!("{what}: {e}"));
        let plan = loaded.plan;
        assert_eq!(plan.buffer_widths(), (case.inputs, case.outputs), "{what}: port buffers");
        let mut driver = (case.driver)();
        assert_eq!(TraceLayout::from_schema(driver.schema), *plan.trace_layout(), "{what}: trace schema");
        assert_eq!(driver.ports, plan.port_schema(), "{what}: ports");
        let mut machine = Machine::new(plan.clone());
        let scalars = input_scalars(&plan);
        let mut want_trace = TraceRecorder::new(driver.schema, TICKS).expect("schema");
        let mut got_trace = TraceRecorder::new(plan.schema(), TICKS).expect("schema");
        let mut words = machine.inputs().to_vec();
        let mut want = machine.outputs().to_vec();
        let mut rng = Rng(0xd1ff ^ c as u64);
        let mut faults = 0;
        for tick in 0..TICKS {
            for s in &scalars {
                if rng.unit() < 0.2 {
                    words[s.word] = random_word(&mut rng, s.scalar);
                }
            }
            faults = (driver.step)(&words, &mut want, Some(&mut want_trace));
            machine.inputs_mut().copy_from_slice(&words);
            machine.step(Some(&mut got_trace));
            assert_eq!(want, machine.outputs(), "{what}: output words at tick {tick}");
        }
        assert_eq!(faults, machine.faults(), "{what}: faults");
        // Trace values bit for bit as a trace file stores them, where every NaN is the one NaN
        // (`stored_bits`: Rust leaves a produced NaN's sign unspecified, and under random NaN
        // inputs nimbro's team layer records −NaN in one build and +NaN in the other). Outputs
        // above are compared with their NaN bits.
        let bits = |v: &[f64]| v.iter().copied().map(nbh_runtime::trace::stored_bits).collect::<Vec<_>>();
        let mut values = 0;
        for l in 0..want_trace.layer_count() {
            assert_eq!(want_trace.row_count(l), got_trace.row_count(l), "{what}: rows of layer {l}");
            for r in 0..want_trace.row_count(l) {
                let (wt, wv) = want_trace.row_at(l, r);
                let (gt, gv) = got_trace.row_at(l, r);
                assert_eq!((wt, bits(wv)), (gt, bits(gv)), "{what}: {} row {r}", want_trace.layer_path(l));
                values += wv.len();
            }
        }
        eprintln!(
            "{what}: {TICKS} ticks, {} scalar inputs, {values} trace values, {faults} faults: same bits",
            scalars.len()
        );
    }
    // Every program directory and every codegen case took part.
    let cases = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../compiler/tests/codegen"))
        .expect("codegen cases")
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "nbh"))
        .count();
    let dirs = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../behaviors/programs"))
        .expect("programs")
        .flatten()
        .filter(|e| e.path().is_dir())
        .count();
    assert_eq!(units.len(), cases + dirs, "units: {units:?}");
}
