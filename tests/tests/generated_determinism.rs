//! Determinism of generated code: two runs of the same program on the same inputs give
//! byte-identical traces (MCAP and CSV); different inputs give different traces.

use std::io::Cursor;

use nbh_behaviors::kid_size::kid_size::{Inputs, Outputs, Robot, SCHEMA};
use nbh_runtime::program::Program;
use nbh_runtime::trace::{TraceRecorder, write_csv, write_mcap};

fn run(seed: u64) -> (Vec<u8>, Vec<u8>, Outputs) {
    let mut robot = Robot::new();
    let mut out = Outputs::default();
    let mut recorder = TraceRecorder::new(&SCHEMA, 4_000).expect("valid schema");
    let mut state = seed;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..3_000 {
        let mut inputs = Inputs::default();
        inputs.ball.conf = next();
        inputs.ball.pos = nbh_runtime::Vec2::new(next() * 3.0 - 1.0, next() - 0.5);
        inputs.imu.accel = nbh_runtime::Vec2::new((next() - 0.5) * 0.1, (next() - 0.5) * 0.1);
        for s in inputs.servo.iter_mut() {
            s.position = next() - 0.5;
            s.temperature = 40.0 + 40.0 * next();
        }
        robot.step(&inputs, &mut out, Some(&mut recorder));
    }
    let mut mcap = Cursor::new(Vec::new());
    write_mcap(&recorder, &mut mcap).expect("MCAP written");
    let mut csv = Vec::new();
    write_csv(&recorder, &mut csv).expect("CSV written");
    (mcap.into_inner(), csv, out)
}

#[test]
fn same_inputs_give_byte_identical_traces() {
    let (mcap_a, csv_a, out_a) = run(7);
    let (mcap_b, csv_b, out_b) = run(7);
    assert!(mcap_a.len() > 10_000, "a real trace: {} bytes", mcap_a.len());
    assert_eq!(mcap_a, mcap_b);
    assert_eq!(csv_a, csv_b);
    assert_eq!(out_a, out_b);
    let (mcap_c, csv_c, _) = run(8);
    assert_ne!(mcap_a, mcap_c);
    assert_ne!(csv_a, csv_c);
}
