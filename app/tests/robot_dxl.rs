//! `nbh robot` with `hardware.kind = "dynamixel"` against `nbh dxl emulate` on a pty: it runs
//! its program on the wall clock through the bus master (a camera from files), and SIGTERM ends it cleanly with every
//! servo relaxed (torque off, read back from the emulator afterwards) and a jitter report; a
//! robot killed outright (SIGKILL) leaves the torque on, which shows the read-back sees the
//! difference; a config with errors is refused before the bus is touched (the emulator saw no
//! instruction); a program that reads `imu` sees the tilt the emulated sensor board reports.
//! Deadlines are generous; every process is killed by its guard.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

mod support;

use std::path::Path;
use std::time::Duration;

use support::processes::{KEY, Proc, nbh, temp_dir};

const WAIT: Duration = Duration::from_secs(60);

/// An emulated chain of 20 DX-117 on Protocol 1.0 and its pty.
fn emulator() -> (Proc, String) {
    emulator_with(&[])
}

/// [`emulator`] with more `nbh dxl emulate` arguments.
fn emulator_with(extra: &[&str]) -> (Proc, String) {
    let mut args = vec!["dxl", "emulate", "--protocol", "1", "--model", "dx117", "--servos", "20"];
    args.extend_from_slice(extra);
    let mut emu = nbh(&args);
    let pty = emu.line_with("pty: ", WAIT).trim_start_matches("pty: ").to_string();
    (emu, pty)
}

fn config(dir: &Path, pty: &str, ids: &str) -> String {
    config_of(dir, pty, ids, "nimbro")
}

fn config_of(dir: &Path, pty: &str, ids: &str, program: &str) -> String {
    config_with(dir, pty, ids, program, "")
}

/// The robot config; `hardware` is added to its `[hardware]` table.
fn config_with(dir: &Path, pty: &str, ids: &str, program: &str, hardware: &str) -> String {
    // A camera from files: one blank frame of the camera model's size.
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    std::fs::write(frames.join("0.yuv"), vec![0u8; 752 * 480 * 2]).unwrap();
    let path = dir.join("dxl.toml");
    std::fs::write(
        &path,
        format!(
            "team = 1\nplayer = 1\nprogram = \"{program}\"\nteam_key = \"{KEY}\"\n\
             [gamecontroller]\nlisten = \"127.0.0.1:0\"\n[team_network]\nlisten = \"127.0.0.1:0\"\nsend_to = [\"127.0.0.1:9\"]\n\
             [hardware]\nkind = \"dynamixel\"\nport = \"{pty}\"\nprotocol = 1\nmodel = \"dx117\"\nservo_ids = [{ids}]\n{hardware}\
             [camera]\nkind = \"files\"\ndirectory = \"{}\"\nfps = 30\n",
            frames.display()
        ),
    )
    .unwrap();
    path.display().to_string()
}

const IDS: &str = "1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20";

/// Torque Enable of servo `id`, read through `nbh dxl read`.
fn torque(pty: &str, id: u8) -> u8 {
    register(pty, id, "torque_enable") as u8
}

/// A DX-117 register of servo `id` by name, read through `nbh dxl read`.
fn register(pty: &str, id: u8, reg: &str) -> u32 {
    let id = id.to_string();
    let mut read =
        nbh(&["dxl", "read", "--port", pty, "--protocol", "1", "--id", &id, "--reg", reg, "--model", "dx117"]);
    assert!(read.wait(WAIT).success(), "{}", read.text());
    let text = read.text();
    let value = text.split(" = ").nth(1).and_then(|v| v.split(' ').next()).expect("a value");
    value.parse().unwrap_or_else(|_| panic!("{text}"))
}

fn run_then(signal: libc::c_int, name: &str) -> (Proc, Proc, String) {
    let dir = temp_dir(name);
    let (emu, pty) = emulator();
    let mut robot = nbh(&["robot", "--config", &config(&dir, &pty, IDS)]);
    robot.line_with("on the Dynamixel bus", WAIT);
    // Some ticks of the program on the bus.
    robot.line_with("plays ", WAIT);
    std::thread::sleep(Duration::from_millis(500));
    // SAFETY: a signal to our own child, which the guard reaps.
    unsafe { libc::kill(robot.child.id() as libc::pid_t, signal) };
    (emu, robot, pty)
}

#[test]
fn sigterm_relaxes_every_servo_and_reports_the_loop_jitter() {
    let (_emu, mut robot, pty) = run_then(libc::SIGTERM, "dxl-term");
    let status = robot.wait(WAIT);
    let text = robot.text();
    assert!(status.success(), "{text}");
    assert!(text.contains("stopped by SIGTERM after") && text.contains("20 servos relaxed (torque off)"), "{text}");
    let jitter = text.lines().find(|l| l.contains("period jitter over")).expect("jitter report");
    assert!(
        jitter.contains("overruns") && jitter.contains("0 bus cycles failed, 0 camera frames unusable"),
        "{jitter}"
    );
    for id in [1, 7, 20] {
        assert_eq!(torque(&pty, id), 0, "servo {id} still has torque on");
    }
}

#[test]
fn a_robot_killed_outright_leaves_the_torque_on() {
    let (_emu, mut robot, pty) = run_then(libc::SIGKILL, "dxl-kill");
    assert!(!robot.wait(WAIT).success());
    // The bus master enabled torque at start; nothing turned it off.
    assert_eq!(torque(&pty, 7), 1);
}

#[test]
fn a_config_with_errors_never_touches_the_bus() {
    let dir = temp_dir("dxl-bad");
    let (mut emu, pty) = emulator();
    let mut robot = nbh(&["robot", "--config", &config(&dir, &pty, "1, 2, 3")]);
    assert_eq!(robot.wait(WAIT).code(), Some(2), "{}", robot.text());
    assert!(robot.text().contains("`hardware.servo_ids` has 3 ids"), "{}", robot.text());
    // SAFETY: a signal to our own child; it stops serving and prints what it saw.
    unsafe { libc::kill(emu.child.id() as libc::pid_t, libc::SIGINT) };
    assert!(emu.wait(WAIT).success(), "{}", emu.text());
    assert!(emu.text().contains("stopped: 0 instructions"), "{}", emu.text());
}

#[test]
fn a_program_that_commands_only_walk_gets_the_hals_gait_on_real_servos() {
    let dir = temp_dir("dxl-walk");
    let lib = Path::new(env!("CARGO_MANIFEST_DIR")).join("../behaviors/lib/robot.nbh");
    let walker = dir.join("walker");
    std::fs::create_dir_all(&walker).unwrap();
    std::fs::write(
        walker.join("walker.nbh"),
        format!(
            "use \"{}\";\nagent Walker {{ layer soccer period 24 ms {{\n\
             actuator walk: vec3 = [0.0, 0.0, 0.0] tau 1.0 -> walk;\n\
             behavior Walk {{ activation = 1; walk <- [0.2, 0.0, 0.3]; }}\n}} }}\n\
             program Walking {{ root player: Walker; }}\n",
            lib.display()
        ),
    )
    .unwrap();
    let (_emu, pty) = emulator();
    let mut robot = nbh(&["robot", "--config", &config_of(&dir, &pty, IDS, walker.to_str().unwrap())]);
    robot.line_with("on the Dynamixel bus", WAIT);
    robot.line_with("the hal's gait engine drives the servos", WAIT);
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: a signal to our own child, which the guard reaps.
    unsafe { libc::kill(robot.child.id() as libc::pid_t, libc::SIGTERM) };
    assert!(robot.wait(WAIT).success(), "{}", robot.text());
    let text = robot.text();
    let line = text.lines().find(|l| l.contains("the gait's odometry summed")).expect("odometry report");
    let metres: f64 = line.split("summed ").nth(1).and_then(|r| r.split(' ').next()).unwrap().parse().unwrap();
    // 0.2 m/s for over a second, less the gait's start ramp.
    assert!(metres > 0.05, "{line}");
    assert!(text.contains("20 servos relaxed (torque off)"), "{text}");
}

/// The `use` line of the robot interface, for programs written by the tests.
fn use_lib() -> String {
    let lib = Path::new(env!("CARGO_MANIFEST_DIR")).join("../behaviors/lib/robot.nbh");
    format!("use \"{}\";", lib.display())
}

#[test]
fn a_program_that_reads_imu_sees_the_tilt_the_sensor_board_reports() {
    let dir = temp_dir("dxl-imu");
    // Servo 1's goal is the accelerometer's x, servo 2's its y (g, taken as rad): the goals the
    // emulator keeps after the robot stopped show what the program read.
    let leaner = dir.join("leaner");
    std::fs::create_dir_all(&leaner).unwrap();
    std::fs::write(
        leaner.join("leaner.nbh"),
        format!(
            "{}\nagent Leaner {{ layer body period 12 ms {{\n\
             input imu = imu;\n\
             actuator x: real = 0.0 tau 1.0 -> goal[0];\n\
             actuator y: real = 0.0 tau 1.0 -> goal[1];\n\
             behavior Show {{ activation = 1; x <- imu.accel.x; y <- imu.accel.y; }}\n}} }}\n\
             program Leaning {{ root player: Leaner; }}\n",
            use_lib()
        ),
    )
    .unwrap();
    // Pitched forward 10°, rolled −20°: x = −sin 10° = −0.174 g, y = cos 10° · sin −20° = −0.337 g.
    let (_emu, pty) = emulator_with(&["--imu-id", "200", "--imu-tilt", "10,-20"]);
    let config = config_with(&dir, &pty, IDS, leaner.to_str().unwrap(), "imu_id = 200\n");
    let mut robot = nbh(&["robot", "--config", &config]);
    robot.line_with("the attitude sensor board (id 200) answers", WAIT);
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: a signal to our own child, which the guard reaps.
    unsafe { libc::kill(robot.child.id() as libc::pid_t, libc::SIGTERM) };
    assert!(robot.wait(WAIT).success(), "{}", robot.text());
    let text = robot.text();
    let line = text.lines().find(|l| l.contains("attitude sensor board 200:")).expect("the board's report");
    let good: u64 = line.split(": ").nth(2).and_then(|r| r.split(' ').next()).unwrap().parse().unwrap();
    assert!(good >= 2 && line.contains("0 sensor faults, 0 saturated samples, stale 0 times"), "{line}");
    // DX-117: 300° over 1024 steps, centre 512. −0.174 rad is −34 steps, −0.337 rad −66 (noise
    // of 2 mg σ moves them by at most a step or two).
    let (x, y) = (register(&pty, 1, "goal_position"), register(&pty, 2, "goal_position"));
    assert!((476..=480).contains(&x), "servo 1's goal {x}: the program did not see a_x = −0.174 g\n{text}");
    assert!((444..=448).contains(&y), "servo 2's goal {y}: the program did not see a_y = −0.337 g\n{text}");
    // A servo the program does not drive stays at its goal of 0 rad.
    assert_eq!(register(&pty, 3, "goal_position"), 512);
}

#[test]
fn a_sensor_board_at_a_servo_id_is_refused_before_the_bus_is_touched() {
    let dir = temp_dir("dxl-imu-bad");
    let (mut emu, pty) = emulator_with(&["--imu-id", "200"]);
    let mut robot = nbh(&["robot", "--config", &config_with(&dir, &pty, IDS, "nimbro", "imu_id = 5\n")]);
    assert_eq!(robot.wait(WAIT).code(), Some(2), "{}", robot.text());
    let text = robot.text();
    assert!(
        text.contains("`hardware.imu_id` = 5 is also in `hardware.servo_ids` (servo 4 of the interface)")
            && text.contains("give it a free one (e.g. 200)"),
        "{text}"
    );
    // SAFETY: a signal to our own child; it stops serving and prints what it saw.
    unsafe { libc::kill(emu.child.id() as libc::pid_t, libc::SIGINT) };
    assert!(emu.wait(WAIT).success(), "{}", emu.text());
    assert!(emu.text().contains("stopped: 0 instructions"), "{}", emu.text());
}
