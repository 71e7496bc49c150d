//! `nbh tournament --shard K/N --out FILE` and `nbh tournament merge`: the shards of a tournament,
//! merged, print exactly what one run prints; a missing or repeated shard is a clear error.

use std::path::PathBuf;
use std::process::Command;

const TOURNAMENT: [&str; 11] =
    ["tournament", "--home", "chaser", "--away", "nimbro", "--games", "3", "--players", "1", "--half-minutes", "0.1"];

fn nbh(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_nbh")).args(args).output().unwrap();
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.code().unwrap_or(-1), text(&out.stdout), text(&out.stderr))
}

fn shard_file(k: usize) -> PathBuf {
    std::env::temp_dir().join(format!("nbh-shard-{}-{k}.jsonl", std::process::id()))
}

#[test]
fn shards_merged_print_what_one_run_prints() {
    let (code, one_run, err) = nbh(&[&TOURNAMENT[..], &["--seed", "5", "--jobs", "1"]].concat());
    assert_eq!(code, 0, "{err}");
    assert!(one_run.starts_with("tournament: chaser vs nimbro, 3 games, 1 v 1, seeds 5..7"), "{one_run}");
    // The referee's and the per-goal statistics are in the shards' lines too (compared below).
    assert!(one_run.contains("\nreferee: stalled ") && one_run.contains("\ngoals of nimbro: "), "{one_run}");
    let files: Vec<PathBuf> = (1..=2).map(shard_file).collect();
    for (k, file) in files.iter().enumerate() {
        let shard = format!("{}/2", k + 1);
        let out = file.to_str().unwrap();
        let (code, text, err) = nbh(&[&TOURNAMENT[..], &["--seed", "5", "--shard", &shard, "--out", out]].concat());
        assert_eq!(code, 0, "{err}");
        assert!(text.starts_with(&format!("shard {shard}: {} of 3 games written", 2 - k)), "{text}");
    }
    let paths: Vec<&str> = files.iter().map(|f| f.to_str().unwrap()).collect();
    // The order of the files does not matter.
    let (code, merged, err) = nbh(&["tournament", "merge", paths[1], paths[0]]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(merged, one_run);

    let (code, _, err) = nbh(&["tournament", "merge", paths[0]]);
    assert_eq!(code, 2);
    assert!(err.contains("1 of the 3 games are missing (games 1)"), "{err}");
    let (code, _, err) = nbh(&["tournament", "merge", paths[0], paths[1], paths[1]]);
    assert_eq!(code, 2);
    assert!(err.contains("given twice"), "{err}");
    let (code, _, err) = nbh(&[&TOURNAMENT[..], &["--shard", "1/2"]].concat());
    assert_eq!(code, 2);
    assert!(err.contains("--shard needs --out"), "{err}");
    for f in files {
        let _ = std::fs::remove_file(f);
    }
}
