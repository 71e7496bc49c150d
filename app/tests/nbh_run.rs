//! `nbh run`: a compiled program on the virtual clock writes its trace; bad arguments exit 2.

use std::process::Command;

#[test]
fn run_writes_traces_and_rejects_bad_arguments() {
    let dir = std::env::temp_dir().join(format!("nbh-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mcap, csv, svg) = (dir.join("t.mcap"), dir.join("t.csv"), dir.join("t.svg"));
    let out = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["run", "example", "--ticks", "60", "--mcap"])
        .arg(&mcap)
        .arg("--csv")
        .arg(&csv)
        .arg("--plot")
        .arg(&svg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("ran 60 ticks of `Example`"));
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    assert!(csv_text.lines().count() > 60, "one row per layer step");
    assert!(std::fs::metadata(&mcap).unwrap().len() > 1000);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // The MCAP reads back and plots through nbhc.
    let png = dir.join("t.png");
    let plot = Command::new(env!("CARGO_BIN_EXE_nbhc")).arg("plot").arg(&mcap).arg("-o").arg(&png).output().unwrap();
    assert_eq!(plot.status.code(), Some(0), "{}", String::from_utf8_lossy(&plot.stderr));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));

    for bad in [&["run", "example", "--ticks", "0"][..], &["run", "nosuchprogram"], &["run", "example", "--ticks", "x"]]
    {
        let out = Command::new(env!("CARGO_BIN_EXE_nbh")).args(bad).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
    }
    let unwritable = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["run", "example", "--ticks", "5", "--csv", "/nonexistent/dir/t.csv"])
        .output()
        .unwrap();
    assert_eq!(unwritable.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unwritable.stderr).contains("cannot create"));
}
