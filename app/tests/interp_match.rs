//! A whole seeded match with the nimbro team interpreted from `behaviors/programs/nimbro` gives
//! the same score, the same statistics and the same MCAP bytes as with the compiled nimbro.

use std::io::Cursor;
use std::path::PathBuf;

use nbh_app::game::{BusMode, MatchOptions, TeamName, VisionMode, play};
use nbh_runtime::trace::{McapOptions, McapSink, TraceStream};

fn recorded_match(home: TeamName, away: TeamName) -> (nbh_app::game::MatchOutcome, Vec<u8>) {
    let sink = McapSink::new(Cursor::new(Vec::new()), "nimbro vs chaser", McapOptions::default()).expect("sink");
    let stream = TraceStream::new(sink).expect("stream");
    let options = MatchOptions {
        players: 2,
        solo: [false; 2],
        seed: 11,
        half_minutes: Some(0.5),
        replay_every: 0,
        verbose: false,
        realtime: false,
        record: Some(stream.tap()),
        bus: BusMode::Direct,
        vision: VisionMode::Simulated,
    };
    let mut outcome = play(&nbh_sim::SimConfig::kid_size(), home, away, &options).expect("a match");
    let recorders = outcome.traces.take().expect("recorded").recorders;
    let sink = stream.finish(recorders).expect("written");
    (outcome, sink.into_inner().into_inner())
}

#[test]
fn an_interpreted_nimbro_plays_the_compiled_nimbros_match_to_the_byte() {
    let compiled = TeamName::parse("nimbro").expect("compiled nimbro");
    let chaser = TeamName::parse("chaser").expect("compiled chaser");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../behaviors/programs/nimbro");
    let source = nbh_interp::Source { paths: vec![dir], program: None };
    let (interpreted, loaded) = TeamName::load(&source, nbh_compiler::diagnostics::Color::Never).expect("loads");
    assert!(interpreted.interpreted() && !compiled.interpreted());
    assert_eq!((interpreted.name(), loaded.program.as_str()), ("nimbro", "Nimbro"));
    assert_ne!(interpreted, compiled);

    let (want, want_bytes) = recorded_match(compiled, chaser);
    let (got, got_bytes) = recorded_match(interpreted, chaser);
    assert_eq!(got.score, want.score);
    assert_eq!(got.ticks, want.ticks);
    assert_eq!((got.falls, got.kicks, got.missed), (want.falls, want.kicks, want.missed));
    assert_eq!(got.possession, want.possession);
    assert!(want.kicks[0] + want.kicks[1] > 0, "the match has kicks: it exercises the behaviors");
    assert!(want_bytes.len() > 100_000, "{} bytes", want_bytes.len());
    assert!(got_bytes == want_bytes, "the MCAP files differ ({} and {} bytes)", got_bytes.len(), want_bytes.len());
}
