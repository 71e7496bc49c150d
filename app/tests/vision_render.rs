//! `nbh vision render`: a frame of a seeded match written as PNG or raw YUYV, the same for the
//! same arguments, found by `nbh vision detect`; bad arguments are refused with a clear error,
//! exit 2, and leave no output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn nbh(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nbh")).args(args).output().expect("nbh runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nbh-vision-render-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_frame_of_a_seeded_match_is_written_and_the_pipeline_reads_it() {
    let dir = temp_dir("ok");
    let (png, yuv, again) = (dir.join("f.png"), dir.join("f.yuv"), dir.join("again.yuv"));
    // The away goalkeeper at tick 200 (ready), its front camera: it faces the field and the
    // yellow goal at the far end.
    let base = ["vision", "render", "--seed", "4", "--robot", "2", "--camera", "0", "--tick", "200"];
    for out in [&png, &yuv, &again] {
        let o = nbh(&[&base[..], &["-o", arg(out)]].concat());
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{stderr}");
        assert!(stderr.contains("robot 2 camera 0 at tick 200") && stderr.contains("READY"), "{stderr}");
    }
    assert_eq!(std::fs::metadata(&yuv).unwrap().len(), 752 * 480 * 2);
    assert_eq!(std::fs::read(&yuv).unwrap(), std::fs::read(&again).unwrap(), "the same frame for the same arguments");
    let frame = nbh_vision::io::load_image(&png).expect("a 752 × 480 PNG");
    assert_eq!((frame.width(), frame.height()), (752, 480));
    let o = nbh(&["vision", "detect", arg(&yuv), "--json"]);
    assert_eq!(o.status.code(), Some(0));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let colours: Vec<&str> = json["goals"].as_array().unwrap().iter().filter_map(|g| g["colour"].as_str()).collect();
    assert_eq!(colours, ["yellow"], "{json}");
    // Another camera of the same robot at kick-off (the default tick) differs.
    let other = dir.join("other.yuv");
    let o = nbh(&["vision", "render", "--seed", "4", "--robot", "2", "--camera", "1", "-o", arg(&other)]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("PLAYING"));
    assert_ne!(std::fs::read(&other).unwrap(), std::fs::read(&yuv).unwrap());
}

#[test]
fn bad_arguments_exit_2_and_write_nothing() {
    let dir = temp_dir("bad");
    let (out, jpg) = (dir.join("f.png"), dir.join("f.jpg"));
    let o = arg(&out);
    let cases: [(&[&str], &str); 7] = [
        (&["--robot", "4", "--camera", "0", "-o", o], "robots 0 to 3"),
        (&["--robot", "0", "--camera", "3", "-o", o], "camera"),
        (&["--robot", "0", "--camera", "0", "-o", arg(&jpg)], ".png or .yuv"),
        (&["--robot", "0", "--camera", "0", "--home", "nosuchteam", "-o", o], "unknown team"),
        (&["--robot", "0", "--camera", "0", "--players", "0", "-o", o], "--players"),
        (&["--robot", "0", "--camera", "0", "--seed", "-1", "-o", o], "a seed is a whole number"),
        (&["--robot", "0", "--camera", "0", "--config", "/nonexistent.toml", "-o", o], "/nonexistent.toml"),
    ];
    for (args, says) in cases {
        let run = nbh(&[&["vision", "render"][..], args].concat());
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left an output");
    }
    // A tick after the end of the (short) match.
    let config = dir.join("short.toml");
    std::fs::write(
        &config,
        "[game]\nhalf_duration = 1\ninitial_time = 0\nready_time = 0\nset_time = 0\nhalf_time_break = 0\n",
    )
    .unwrap();
    let run = nbh(&[
        "vision",
        "render",
        "--robot",
        "0",
        "--camera",
        "0",
        "--tick",
        "100000",
        "--config",
        arg(&config),
        "-o",
        o,
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("the match is over at tick") && stderr.contains("smaller --tick"), "{stderr}");
    assert!(!out.exists());
    // An output that cannot be written: exit 1.
    let run = nbh(&["vision", "render", "--robot", "0", "--camera", "0", "--tick", "1", "-o", "/no/such/dir/f.png"]);
    assert_eq!(run.status.code(), Some(1), "{}", String::from_utf8_lossy(&run.stderr));
}
