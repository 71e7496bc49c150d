//! `nbhc test`: the report on standard output, exit 0 when every test passes, 1 when one fails,
//! 2 when the files do not check or cannot be read (docs/language.md §19.4).

use std::path::PathBuf;
use std::process::{Command, Output};

fn nbhc_test(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nbhc")).arg("test").args(["--color", "never"]).args(args).output().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nbhc-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const PROGRAM: &str = r#"hardware { in x: real; out y: real; }
agent A { layer l period 12 ms { input x = x; actuator y: real = 0.0 -> y; behavior Copy { activation = 1; y <- x; } } }
program P { root a: A; }
"#;

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn passing_failing_and_broken_tests_have_their_exit_status() {
    let dir = scratch("status");
    std::fs::write(dir.join("program.nbh"), PROGRAM).unwrap();
    let pass = dir.join("pass.nbh");
    std::fs::write(&pass, "use \"program.nbh\";\ntest \"copies\" { at 0 s: x = 2.0, expect y == 2.0; }\n").unwrap();
    let out = nbhc_test(&[pass.as_os_str()]);
    assert_eq!(out.status.code(), Some(0), "{}{}", text(&out.stdout), text(&out.stderr));
    assert!(text(&out.stdout).contains("test copies ... ok\n"), "{}", text(&out.stdout));
    assert!(text(&out.stdout).ends_with("test result: ok. 1 passed; 0 failed\n"), "{}", text(&out.stdout));

    let fail = dir.join("fail.nbh");
    std::fs::write(&fail, "use \"program.nbh\";\ntest \"copies\" { at 0 s: x = 2.0; after 12 ms: expect y == 3.0; }\n")
        .unwrap();
    let out = nbhc_test(&[fail.as_os_str()]);
    assert_eq!(out.status.code(), Some(1));
    let report = text(&out.stdout);
    assert!(report.contains("error: expectation failed after tick 1 (0.012 s)"), "{report}");
    assert!(report.contains("y = 2.0"), "{report}");
    assert!(report.contains("fail.nbh:2:"), "{report}");
    assert!(report.ends_with("test result: FAILED. 0 passed; 1 failed\n"), "{report}");

    // A directory: every `.nbh` file in it, one compilation (here two failing tests and one passing).
    let out = nbhc_test(&[dir.as_os_str()]);
    assert_eq!(out.status.code(), Some(2), "two tests named `copies`: E0202, no test runs");
    assert!(text(&out.stderr).contains("error[E0202]"), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("no test runs"), "{}", text(&out.stderr));
    assert!(out.stdout.is_empty());

    let broken = dir.join("broken.nbh");
    std::fs::write(&broken, "use \"program.nbh\";\ntest \"t\" { at 0 s: expect z == 1.0; }\n").unwrap();
    let out = nbhc_test(&[broken.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("error[E0602]"), "{}", text(&out.stderr));

    let missing = nbhc_test(&[std::ffi::OsStr::new("/nonexistent/tests.nbh")]);
    assert_eq!(missing.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_teams_pass_their_tests_from_the_command_line() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../behaviors/programs");
    for team in ["chaser", "osaka", "nimbro"] {
        let out = nbhc_test(&[root.join(team).as_os_str()]);
        assert_eq!(out.status.code(), Some(0), "{team}:\n{}{}", text(&out.stdout), text(&out.stderr));
    }
}
