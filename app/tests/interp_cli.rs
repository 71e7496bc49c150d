//! The interpreter from the command line: a team loaded from a directory plays a match, a team
//! with errors is refused with the compiler's diagnostics (exit 1) before any game, and `nbh run
//! PATH` feeds any program from CSV or MCAP inputs per port, refusing bad inputs files (exit 2).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn nbh(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nbh")).args(args).output().expect("nbh runs")
}

fn text(out: &Output) -> (String, String) {
    (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nbh-interp-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

/// A copy of the nimbro team in `dir`, its program renamed `Mine`, with the robot interface's
/// library found where the original finds it; `edit` changes the team file on the way.
fn copy_nimbro(dir: &Path, edit: impl Fn(&str, String) -> String) {
    let library = repo("behaviors/lib/robot.nbh").canonicalize().expect("the interface library");
    for entry in std::fs::read_dir(repo("behaviors/programs/nimbro")).expect("nimbro") {
        let path = entry.expect("entry").path();
        let name = path.file_name().expect("name").to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).expect("read");
        let text = text
            .replace("use \"../../lib/robot.nbh\";", &format!("use {:?};", library.display().to_string()))
            .replace("program Nimbro {", "program Mine {");
        std::fs::write(dir.join(&name), edit(&name, text)).expect("write");
    }
}

#[test]
fn a_team_from_a_temporary_directory_plays_a_match() {
    let dir = temp_dir("team");
    copy_nimbro(&dir, |_, t| t);
    let home = dir.display().to_string();
    let out = nbh(&["match", "--home", &home, "--away", "chaser", "--players", "1", "--half-minutes", "0.1"]);
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    let team = dir.file_name().expect("name").to_string_lossy().into_owned();
    assert!(
        stdout.contains(&format!("home: team `{team}` = program `Mine` of `{home}` (6 files), interpreted")),
        "{stdout}"
    );
    assert!(stdout.contains(&format!("result: {team} ")), "{stdout}");
    // `PATH:Program` chooses the program, also when there is only one.
    let chosen = format!("{home}:Mine");
    let out = nbh(&["penalty", "--home", &chosen, "--away", "osaka", "--kicks", "1"]);
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("penalties: "), "{stdout}");
    let out = nbh(&[
        "tournament",
        "--home",
        &home,
        "--away",
        "osaka",
        "--games",
        "2",
        "--players",
        "1",
        "--half-minutes",
        "0.05",
    ]);
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains(&format!("home: team `{team}` = program `Mine`")), "{stdout}");
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

#[test]
fn a_broken_team_is_refused_with_the_compilers_diagnostics_before_the_match() {
    let dir = temp_dir("broken");
    copy_nimbro(&dir, |name, t| {
        if name == "joints.nbh" { t.replace("activation = 1;", "activation = no_such_sensor;") } else { t }
    });
    let home = dir.display().to_string();
    for command in ["match", "tournament", "penalty"] {
        let out = nbh(&[command, "--home", "chaser", "--away", &home]);
        let (stdout, stderr) = text(&out);
        assert_eq!(out.status.code(), Some(1), "{command}: {stdout}\n{stderr}");
        assert!(stderr.contains("error[E0"), "{command}: the diagnostics: {stderr}");
        assert!(stderr.contains("joints.nbh"), "{command}: the place: {stderr}");
        assert!(stderr.contains(&format!("the away team `{home}` cannot play")), "{stderr}");
        assert!(!stdout.contains("match:") && !stdout.contains("result:"), "{command}: no game: {stdout}");
    }
    // Two programs: the error says how to choose one.
    let two = temp_dir("two");
    copy_nimbro(&two, |name, t| match name {
        "robot.nbh" => t + "\nprogram Other { period 12 ms; root team: Team; }\n",
        // The team's tests name no program: with two they would be the first error.
        "tests.nbh" => "// no tests: this directory has two programs\n".to_string(),
        _ => t,
    });
    let out = nbh(&["match", "--home", &two.display().to_string()]);
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("2 programs (Mine, Other); choose one with"), "{stderr}");
    assert!(stderr.contains(":Mine`"), "{stderr}");
    let out = nbh(&["match", "--home", &format!("{}:Nope", two.display())]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out).1.contains("no program `Nope`"), "{}", text(&out).1);
    // A program with hardware of its own is no team.
    let out = nbh(&["match", "--home", &repo("behaviors/programs/example").display().to_string()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out).1.contains("not written against the robot interface"), "{}", text(&out).1);
    // An unreadable path and an unknown name are usage errors.
    let out = nbh(&["match", "--home", "/nonexistent/team"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out).1.contains("cannot read `/nonexistent/team`"), "{}", text(&out).1);
    // A team's name is the compiled team, also next to a directory of that name.
    let out = Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["penalty", "--home", "nimbro", "--kicks", "1"])
        .current_dir(repo("behaviors/programs"))
        .output()
        .expect("nbh runs");
    assert_eq!(out.status.code(), Some(0));
    assert!(!text(&out).0.contains("interpreted"), "{}", text(&out).0);
    let out = nbh(&["match", "--home", "nosuchteam"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out).1.contains("unknown team `nosuchteam`"), "{}", text(&out).1);
    std::fs::remove_dir_all(&dir).expect("cleanup");
    std::fs::remove_dir_all(&two).expect("cleanup");
}

/// A program of its own hardware: `y` follows `x` while `flag` holds, else `-x`; `mode` and the
/// array `v` are read too.
const PROGRAM: &str = "
enum Mode { Slow, Fast }
hardware { in x: real; in flag: bool; in mode: Mode; in v[2]: vec2; out y: real; out speed: real; }
agent A {
    layer main period 12 ms {
        input x = x;
        input flag = flag;
        input mode = mode;
        input v1 = v[1];
        actuator y: real = 0.0 -> y;
        actuator speed: real = 0.0 -> speed;
        behavior Follow { activation = if flag { 1 } else { 0 }; y <- x; }
        behavior Mirror { activation = if flag { 0 } else { 1 }; y <- -x; }
        behavior Pace { activation = 1; speed <- if mode == Mode::Fast { v1.y } else { 0.0 }; }
    }
}
program P { root a: A; }
";

fn column(trace: &nbh_runtime::trace::Trace, name: &str) -> Vec<f64> {
    let layer = &trace.layers[0];
    let c = layer.columns.iter().position(|c| c.name == name).expect("column");
    let w = layer.columns.len();
    (0..layer.ticks.len()).map(|r| layer.values[r * w + c]).collect()
}

#[test]
fn run_feeds_any_program_from_csv_and_mcap_inputs_per_port() {
    let dir = temp_dir("run");
    std::fs::write(dir.join("p.nbh"), PROGRAM).expect("program");
    let program = dir.join("p.nbh").display().to_string();
    let csv = dir.join("in.csv");
    std::fs::write(&csv, "tick,t,inputs/x:sensor,inputs/flag:sensor\n0,0.0,1.5,1\n10,0.12,2.5,0\n").expect("csv");
    let out_csv = dir.join("out.csv");
    let out = nbh(&[
        "run",
        &program,
        "--ticks",
        "20",
        "--inputs",
        &csv.display().to_string(),
        "--csv",
        &out_csv.display().to_string(),
    ]);
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("program `P` of") && stdout.contains("inputs: 2 columns of"), "{stdout}");
    assert!(stdout.contains("ran 20 ticks of `P` (1 layers)"), "{stdout}");
    let trace = nbh_runtime::trace::read_trace(&out_csv).expect("the trace");
    let y = column(&trace, "y");
    assert_eq!(y.len(), 20);
    assert!(y[..10].iter().all(|&v| v == 1.5), "{y:?}");
    assert!(y[10..].iter().all(|&v| v == -2.5), "{y:?}");

    // The same from MCAP, written by the runtime's trace writer, with an enum and an array port.
    use nbh_runtime::trace::{ColumnKind, LayoutLayer, TraceColumn, TraceLayout, TraceRecorder};
    let cols = ["x", "flag", "mode", "v[1].y"];
    let layout = TraceLayout {
        program: "inputs".into(),
        base_period_us: 12_000,
        layers: vec![LayoutLayer {
            path: "inputs".into(),
            period_ticks: 5,
            columns: cols.iter().map(|c| TraceColumn { name: c.to_string(), kind: ColumnKind::Sensor }).collect(),
        }],
    };
    let mut rec = TraceRecorder::with_layout(layout, 100).expect("layout");
    rec.row(0, 0).copy_from_slice(&[0.5, 1.0, 1.0, 0.75]);
    rec.row(0, 5).copy_from_slice(&[0.25, 0.0, 0.0, 0.75]);
    let mcap = dir.join("in.mcap");
    nbh_runtime::trace::write_mcap(&rec, std::fs::File::create(&mcap).expect("file")).expect("mcap");
    let out = nbh(&[
        "run",
        &program,
        "--ticks",
        "8",
        "--inputs",
        &mcap.display().to_string(),
        "--csv",
        &out_csv.display().to_string(),
    ]);
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    let trace = nbh_runtime::trace::read_trace(&out_csv).expect("the trace");
    assert_eq!(column(&trace, "y"), [0.5, 0.5, 0.5, 0.5, 0.5, -0.25, -0.25, -0.25]);
    assert_eq!(column(&trace, "speed"), [0.75, 0.75, 0.75, 0.75, 0.75, 0.0, 0.0, 0.0]);

    // Bad inputs files: named column, type and tick; nothing runs.
    for (body, want) in [
        (
            "tick,t,inputs/z:sensor\n0,0.0,1\n",
            "column `inputs/z` is no input of program `P`; its input columns are x, flag, mode, v[0].x, v[0].y, v[1].x, v[1].y",
        ),
        ("tick,t,inputs/flag:sensor\n0,0.0,1\n3,0.036,0.5\n", "input `flag` at tick 3: a bool must be 0 or 1, not 0.5"),
        (
            "tick,t,inputs/mode:sensor\n0,0.0,2\n",
            "input `mode` at tick 0: an enum must be a variant index from 0 to 1, not 2",
        ),
        ("tick,t,a/x:sensor,b/x:sensor\n0,0.0,1,2\n", "input `x` is given by two columns"),
        ("tick,t,inputs/x\n", "has no `:<kind>`"),
    ] {
        std::fs::write(&csv, body).expect("csv");
        let out = nbh(&["run", &program, "--ticks", "5", "--inputs", &csv.display().to_string()]);
        let (stdout, stderr) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{body}: {stderr}");
        assert!(stderr.contains(want), "{body}: {stderr}");
        assert!(stderr.contains("in.csv"), "{body}: names the file: {stderr}");
        assert!(!stdout.contains("ran "), "{stdout}");
    }
    // A program with errors: the diagnostics, exit 1; `--inputs` for a compiled program: exit 2.
    std::fs::write(dir.join("bad.nbh"), PROGRAM.replace("y <- x;", "y <- flag;")).expect("bad");
    let out = nbh(&["run", &dir.join("bad.nbh").display().to_string(), "--ticks", "5"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out).1.contains("error[E0"), "{}", text(&out).1);
    let out = nbh(&["run", "example", "--inputs", &csv.display().to_string()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out).1.contains("--inputs feeds a program given by path"), "{}", text(&out).1);
    std::fs::remove_dir_all(&dir).expect("cleanup");
}
