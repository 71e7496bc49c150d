//! `nbh challenge`: each technical challenge runs to a verdict with its time, the same for a
//! seed; `nimbro`'s challenge behaviors complete each one; a bad argument is a usage error.

use std::process::Command;

fn nbh(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_nbh")).args(args).output().unwrap();
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.code().unwrap_or(-1), text(&out.stdout), text(&out.stderr))
}

#[test]
fn every_challenge_ends_with_a_verdict_and_is_deterministic() {
    for challenge in ["obstacles", "slalom", "passing"] {
        let (code, out, err) = nbh(&["challenge", challenge, "--seed", "3"]);
        assert_eq!(code, 0, "{err}");
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[0], format!("challenge: {challenge}, team nimbro, seed 3"));
        assert!(lines[1].starts_with("course: "), "{out}");
        let result = lines.last().unwrap();
        assert!(result.starts_with("result: success in ") || result.starts_with("result: failed: "), "{out}");
        assert!(result.ends_with(" pole touches)"), "{out}");
        assert_eq!(nbh(&["challenge", challenge, "--seed", "3"]).1, out, "same seed, same attempt");
        // `nimbro`'s team level plays each challenge with its own behavior (`config.task`):
        // on this seed each one succeeds, in about 41 s, 51 s and 8 s (the paper's robot walked
        // the obstacles in 16.46 s). Its soccer behaviors alone failed the slalom on every seed.
        let seconds: f64 = result
            .strip_prefix("result: success in ")
            .and_then(|rest| rest.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{challenge}: {result}"));
        let limit = if challenge == "passing" { 20.0 } else { 90.0 };
        assert!(seconds > 3.0 && seconds < limit, "{challenge}: {result}");
        assert!(result.ends_with("(0 pole touches)"), "{result}");
    }
}

#[test]
fn an_unknown_challenge_is_a_usage_error() {
    let (code, _, err) = nbh(&["challenge", "juggling"]);
    assert_eq!(code, 2);
    assert!(err.contains("obstacles") && err.contains("slalom") && err.contains("passing"), "{err}");
}
