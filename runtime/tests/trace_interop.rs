//! The MCAP project's own Python reader and ROS 2 decoder read nbh's traces. The packages come
//! from PyPI (`bash .ci/trace-deps.sh`); outside CI the test is reported as ignored in the
//! `cargo test` summary, with what it needs, when they are missing (a libtest-mimic harness decides
//! at run time); in CI a missing package fails it.

use std::io::Cursor;
use std::process::Command;

use nbh_runtime::clock::VirtualClock;
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::trace::{TraceRecorder, TraceTable, write_mcap};

fn record(ticks: u64, capacity: u64) -> TraceRecorder {
    let mut rec = TraceRecorder::new(&DEMO_SCHEMA, capacity).unwrap();
    let mut plant = DemoPlant::new();
    VirtualClock::new().run(&mut DemoProgram::new(), &mut plant, ticks, Some(&mut rec));
    rec
}

fn mcap_bytes(t: &impl TraceTable) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    write_mcap(t, &mut out).unwrap();
    out.into_inner()
}

/// `Err(why)` unless `python3 -c "import mcap, mcap_ros2.decoder"` works.
fn python_mcap_available() -> Result<(), String> {
    let probe = Command::new("python3").args(["-c", "import mcap, mcap_ros2.decoder"]).output();
    match probe {
        Ok(out) if out.status.success() => Ok(()),
        Ok(out) => Err(format!("python3 cannot import mcap_ros2: {}", String::from_utf8_lossy(&out.stderr).trim())),
        Err(e) => Err(format!("python3 is not runnable: {e}")),
    }
}

fn main() {
    let args = libtest_mimic::Arguments::from_args();
    let available = python_mcap_available();
    let in_ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    let missing = available.is_err() && !in_ci;
    let trial = libtest_mimic::Trial::test("python_mcap_ros2_support_decodes_the_trace", move || {
        available.map_err(|why| format!("{why}; install it with `bash .ci/trace-deps.sh` (CI does)"))?;
        python_mcap_ros2_support_decodes_the_trace();
        Ok(())
    })
    .with_kind("needs python3 with mcap and mcap-ros2-support")
    .with_ignored_flag(missing);
    libtest_mimic::run(&args, vec![trial]).exit();
}

/// The MCAP libraries' own Python reader and ROS 2 decoder (PyPI `mcap`, `mcap-ros2-support`, the
/// code Foxglove's team maintains) read the file: chunk and data-section CRCs, summary and
/// statistics, and every message, every field, bit-exact.
fn python_mcap_ros2_support_decodes_the_trace() {
    let dir = std::env::temp_dir().join(format!("nbh-runtime-python-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("demo.mcap");
    // Three chunk spans of 1,024 ticks.
    let rec = record(2_100, 3_000);
    std::fs::write(&path, mcap_bytes(&rec)).unwrap();
    let script = r#"
import struct, sys
from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Footer
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
# Every record in file order, with the chunk and data-section CRCs checked.
records = list(StreamReader(open(sys.argv[1], "rb"), validate_crcs=True, emit_chunks=True).records)
assert isinstance(records[-1], Footer) and any(isinstance(r, DataEnd) for r in records)
chunks = [r for r in records if isinstance(r, Chunk)]
assert all(c.compression == "zstd" and c.uncompressed_crc != 0 for c in chunks)
reader = make_reader(open(sys.argv[1], "rb"), validate_crcs=True, decoder_factories=[DecoderFactory()])
summary = reader.get_summary()
assert len(summary.chunk_indexes) == len(chunks) >= 3
assert summary.statistics.chunk_count == len(chunks)
assert summary.statistics.message_count == sum(summary.statistics.channel_message_counts.values()) == 2100
bits = lambda x: struct.unpack("<Q", struct.pack("<d", x))[0]
for schema, channel, message, m in reader.iter_decoded_messages():
    assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
    layers = [m.body_skills, m.soccer]
    for l, layer in enumerate(layers):
        if m.stepped[0] & (1 << l):
            values = [bits(getattr(layer, f)) for f in layer.__slots__]
            print(l, m.tick, message.log_time, " ".join(map(str, values)))
"#;
    let out = Command::new("python3").arg("-c").arg(script).arg(&path).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut expected = String::new();
    let to = [rec.row_count(0), rec.row_count(1)];
    let mut cursor = [0, 0];
    // The rows in message order: ticks ascending, layers in order within a tick.
    while let Some(tick) = (0..2).filter(|&l| cursor[l] < to[l]).map(|l| rec.row_at(l, cursor[l]).0).min() {
        for l in 0..2 {
            if cursor[l] < to[l] && rec.row_at(l, cursor[l]).0 == tick {
                let values: Vec<String> = rec.row_at(l, cursor[l]).1.iter().map(|v| v.to_bits().to_string()).collect();
                expected.push_str(&format!("{l} {tick} {} {}\n", tick * 12_000_000, values.join(" ")));
                cursor[l] += 1;
            }
        }
    }
    assert_eq!(String::from_utf8_lossy(&out.stdout), expected);
    std::fs::remove_dir_all(&dir).unwrap();
}
