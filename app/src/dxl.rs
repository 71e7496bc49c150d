//! `nbh dxl ...`: Dynamixel tools for humans (issue 4), like a small Dynamixel Wizard.
//!
//! - `emulate`: serve an emulated servo chain (optionally with the attitude sensor board,
//!   `--imu-id`) on a pty (first line `pty: <path>`) until interrupted.
//! - `scan`: list the servos on a port with model and firmware.
//! - `ping`, `read`, `write`: single servos and registers.
//!
//! Exit codes: 0 success, 1 the operation failed (no answer, refused), 2 usage or I/O error
//! (bad arguments, port missing or busy).
//!
//! Arguments are checked before any port is opened: baud rate and reply timeout within
//! [`BAUD_RANGE`] and [`TIMEOUT_MS_RANGE`] (clap refuses the rest), an ID that the protocol
//! has, a `--model` that speaks the chosen protocol. `--id 254` is the broadcast ID: `write`
//! sends to every servo and waits for no reply (there is none); `read` and `ping` refuse it,
//! as no single servo would answer.

use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use clap::{Args, Subcommand};
use nbh_hal::dxl::cli::{describe, format_value, interrupt_flag, parse_ids, parse_value, scan, value_bytes};
use nbh_hal::dxl::control_table::reg_name;
use nbh_hal::dxl::emulator::{ChainConfig, FaultConfig, ImuBoardConfig, PtyEmulator, ServoSpec};
use nbh_hal::dxl::imu::IMU_MAX_ID;
use nbh_hal::dxl::{BROADCAST_ID, Client, ClientError, Model, Protocol, SerialTransport};

/// Baud rates accepted (bit/s): from the slowest rate the models support to the fastest.
const BAUD_RANGE: std::ops::RangeInclusive<i64> = 9_600..=4_500_000;
/// Reply timeouts accepted (ms): a servo answers within a millisecond or two; a USB adapter
/// adds its latency timer (16 ms by default); ten seconds is beyond any of them.
const TIMEOUT_MS_RANGE: std::ops::RangeInclusive<u64> = 1..=10_000;

#[derive(Args)]
pub struct DxlArgs {
    #[command(subcommand)]
    command: DxlCommand,
}

#[derive(Subcommand)]
enum DxlCommand {
    /// Serve an emulated servo chain on a new pty until interrupted (Ctrl-C).
    Emulate(EmulateArgs),
    /// List the servos that answer on a port.
    Scan(ScanArgs),
    /// Ping one servo and print its model and firmware.
    Ping(TargetArgs),
    /// Read one register (or a block of bytes).
    Read(ReadArgs),
    /// Write one register.
    Write(WriteArgs),
}

#[derive(Args)]
struct EmulateArgs {
    /// Protocol: 1 or 2.
    #[arg(long, value_parser = Protocol::parse)]
    protocol: Protocol,
    /// Number of servos (IDs 1..=N unless --ids is given).
    #[arg(long, default_value_t = 20)]
    servos: u8,
    /// Servo model: rx64, dx117, mx28, mx64, mx106 or xm430 (default rx64 on 1, xm430 on 2).
    #[arg(long, value_parser = Model::parse)]
    model: Option<Model>,
    /// Explicit IDs, e.g. `1-12,20`; overrides --servos.
    #[arg(long)]
    ids: Option<String>,
    /// Baud rate the servos are set to; wire time is charged at this rate (9600 to 4500000).
    #[arg(long, default_value_t = 1_000_000, value_parser = clap::value_parser!(u32).range(BAUD_RANGE))]
    baud: u32,
    /// Initial Return Delay Time (2 µs units); default is the factory 250.
    #[arg(long)]
    return_delay: Option<u8>,
    /// Faults: `drop=RATE,corrupt=RATE,silent=ID+ID,error=ID:overheating+overload,stale=ID,seed=N`.
    #[arg(long, value_parser = FaultConfig::parse)]
    faults: Option<FaultConfig>,
    /// Put the attitude sensor board (the trunk's IMU) on the chain at this ID: 0 to 252, not a
    /// servo's.
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=i64::from(IMU_MAX_ID)))]
    imu_id: Option<u8>,
    /// The board's constant tilt in degrees, `PITCH,ROLL` (each -90 to 90; positive pitch leans
    /// forward, positive roll right); default upright.
    #[arg(long, value_parser = parse_tilt, requires = "imu_id", allow_hyphen_values = true)]
    imu_tilt: Option<Tilt>,
    /// Seed of the board's noise (default 1).
    #[arg(long, requires = "imu_id")]
    imu_seed: Option<u64>,
}

/// A constant tilt of the trunk, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tilt {
    pitch: f64,
    roll: f64,
}

/// Parses `PITCH,ROLL` in degrees, each -90 to 90.
fn parse_tilt(text: &str) -> Result<Tilt, String> {
    let bad = || format!("`{text}` is not a tilt: write `PITCH,ROLL` in degrees, each -90 to 90 (e.g. `10,-5`)");
    let (pitch, roll) = text.split_once(',').ok_or_else(bad)?;
    let angle = |v: &str| v.trim().parse::<f64>().ok().filter(|a| (-90.0..=90.0).contains(a)).ok_or_else(bad);
    Ok(Tilt { pitch: angle(pitch)?, roll: angle(roll)? })
}

#[derive(Args)]
struct PortArgs {
    /// Serial port, e.g. /dev/ttyUSB0 (or the pty printed by `nbh dxl emulate`).
    #[arg(long)]
    port: String,
    /// Baud rate (9600 to 4500000).
    #[arg(long, default_value_t = 1_000_000, value_parser = clap::value_parser!(u32).range(BAUD_RANGE))]
    baud: u32,
    /// Protocol: 1 or 2.
    #[arg(long, value_parser = Protocol::parse)]
    protocol: Protocol,
    /// Reply timeout beyond wire time, ms, 1 to 10000 (USB adapters need ~16 unless their latency
    /// timer is lowered).
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u64).range(TIMEOUT_MS_RANGE))]
    timeout_ms: u64,
}

#[derive(Args)]
struct ScanArgs {
    #[command(flatten)]
    port: PortArgs,
    /// IDs to try, e.g. `1-30` (default: every ID of the protocol).
    #[arg(long)]
    ids: Option<String>,
}

#[derive(Args)]
struct TargetArgs {
    #[command(flatten)]
    port: PortArgs,
    /// Servo ID (0–253 on 1.0, 0–252 on 2.0); 254 is the broadcast ID (`write` only).
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=254))]
    id: u8,
}

#[derive(Args)]
struct RegisterArgs {
    /// Register address.
    #[arg(long, conflicts_with = "reg")]
    addr: Option<u16>,
    /// Register name, e.g. present_position (the model is asked from the servo unless --model).
    #[arg(long)]
    reg: Option<String>,
    /// Servo model, for --reg without asking the servo.
    #[arg(long, value_parser = Model::parse)]
    model: Option<Model>,
}

#[derive(Args)]
struct ReadArgs {
    #[command(flatten)]
    target: TargetArgs,
    #[command(flatten)]
    register: RegisterArgs,
    /// Bytes to read (default: the register's size, or 1 with --addr).
    #[arg(long)]
    len: Option<u16>,
}

#[derive(Args)]
struct WriteArgs {
    #[command(flatten)]
    target: TargetArgs,
    #[command(flatten)]
    register: RegisterArgs,
    /// Value, decimal or 0x-hex.
    #[arg(long, value_parser = parse_value)]
    value: u32,
    /// Bytes to write (default: the register's size, or 1 with --addr).
    #[arg(long)]
    len: Option<u16>,
    /// Do not wait for a status packet (servos at Status Return Level 0 or 1).
    #[arg(long)]
    no_reply: bool,
}

/// How a subcommand ended, with the exit code it maps to.
#[derive(Debug)]
enum Failure {
    /// Bad arguments or I/O trouble: exit 2.
    Usage(String),
    /// The operation itself failed: exit 1.
    Operation(String),
}

impl From<ClientError> for Failure {
    fn from(e: ClientError) -> Self {
        match e {
            ClientError::Transport(_) | ClientError::Packet(_) => Failure::Usage(e.to_string()),
            _ => Failure::Operation(e.to_string()),
        }
    }
}

pub fn run(args: DxlArgs) -> ExitCode {
    exit_code(execute(args, &mut std::io::stdout()))
}

/// The exit code of a command's outcome; the error goes to stderr.
fn exit_code(result: Result<(), Failure>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(Failure::Operation(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// Runs one subcommand, printing its results to `out` (a client may close our stdout early,
/// so printing never fails the command).
fn execute(args: DxlArgs, out: &mut dyn Write) -> Result<(), Failure> {
    match args.command {
        DxlCommand::Emulate(a) => emulate(a, out),
        DxlCommand::Scan(a) => run_scan(a, out),
        DxlCommand::Ping(a) => ping(a, out),
        DxlCommand::Read(a) => read(a, out),
        DxlCommand::Write(a) => write(a, out),
    }
}

/// `Ok(true)` for the broadcast ID, `Ok(false)` for a servo ID of `protocol`.
fn is_broadcast(id: u8, protocol: Protocol) -> Result<bool, Failure> {
    if id == BROADCAST_ID {
        return Ok(true);
    }
    if id > protocol.max_servo_id() {
        return Err(Failure::Usage(format!(
            "--id {id} is not a servo ID on Protocol {protocol} (0–{}) nor the broadcast ID {BROADCAST_ID}",
            protocol.max_servo_id()
        )));
    }
    Ok(false)
}

/// A `--model` must speak the chosen protocol; checked before the port is opened.
fn check_model(model: Option<Model>, protocol: Protocol) -> Result<(), Failure> {
    model.map_or(Ok(()), |m| m.check_protocol(protocol).map_err(Failure::Usage))
}

fn emulate(a: EmulateArgs, out: &mut dyn Write) -> Result<(), Failure> {
    let model = a.model.unwrap_or(match a.protocol {
        Protocol::V1 => Model::Rx64,
        Protocol::V2 => Model::Xm430,
    });
    model.check_protocol(a.protocol).map_err(Failure::Usage)?;
    let ids = match &a.ids {
        Some(spec) => parse_ids(spec, a.protocol).map_err(Failure::Usage)?,
        None if a.servos == 0 || a.servos > a.protocol.max_servo_id() => {
            return Err(Failure::Usage(format!(
                "--servos {} is out of range: use 1 to {}",
                a.servos,
                a.protocol.max_servo_id()
            )));
        }
        None => (1..=a.servos).collect(),
    };
    let config = ChainConfig {
        protocol: a.protocol,
        baud: a.baud,
        servos: ids.iter().map(|&id| ServoSpec { id, model }).collect(),
        return_delay: a.return_delay,
        faults: a.faults.unwrap_or_default(),
        imu: a.imu_id.map(|id| {
            let tilt = a.imu_tilt.unwrap_or(Tilt { pitch: 0.0, roll: 0.0 });
            ImuBoardConfig {
                id,
                pitch_deg: tilt.pitch,
                roll_deg: tilt.roll,
                seed: a.imu_seed.unwrap_or(1),
                ..ImuBoardConfig::default()
            }
        }),
        ..ChainConfig::uniform(a.protocol, model, 1, a.baud)
    };
    // Refused before anything is opened (e.g. a board at a servo's ID).
    config.validate().map_err(Failure::Usage)?;
    let board = config.imu.as_ref().map_or(String::new(), |b| {
        format!(" and the attitude sensor board (ID {}, pitch {}°, roll {}°)", b.id, b.pitch_deg, b.roll_deg)
    });
    let interrupted = interrupt_flag();
    let emulator = PtyEmulator::spawn(&config).map_err(Failure::Usage)?;
    // A client may close our stdout after reading the first line: never panic on that.
    let _ = writeln!(out, "pty: {}", emulator.path());
    let _ = writeln!(
        out,
        "serving {} × {} (IDs {}){board} on Protocol {} at {} baud; Ctrl-C stops",
        config.servos.len(),
        model,
        summarize_ids(&ids),
        a.protocol,
        a.baud
    );
    let _ = out.flush();
    while !interrupted.load(Ordering::SeqCst) && !emulator.is_finished() {
        std::thread::sleep(Duration::from_millis(50));
    }
    let stats = emulator.stop().map_err(Failure::Usage)?;
    eprintln!(
        "stopped: {} instructions, {} replies, {} dropped (faults), {} unsent (client not reading), {} corrupted \
         bytes, {} bad packets, {} noise bytes",
        stats.instructions,
        stats.replies,
        stats.dropped_replies,
        stats.unsent_replies,
        stats.corrupted_bytes,
        stats.bad_packets,
        stats.noise_bytes
    );
    Ok(())
}

fn summarize_ids(ids: &[u8]) -> String {
    match (ids.first(), ids.last()) {
        (Some(first), Some(last)) if usize::from(last - first) + 1 == ids.len() => {
            format!("{first}-{last}")
        }
        _ => ids.iter().map(u8::to_string).collect::<Vec<_>>().join(","),
    }
}

fn open(p: &PortArgs) -> Result<Client<SerialTransport>, Failure> {
    let transport = SerialTransport::open(&p.port, p.baud).map_err(|e| Failure::Usage(e.to_string()))?;
    let mut client = Client::new(transport, p.protocol);
    client.margin = Duration::from_millis(p.timeout_ms);
    Ok(client)
}

fn run_scan(a: ScanArgs, out: &mut dyn Write) -> Result<(), Failure> {
    let p = &a.port;
    let default_ids = format!("0-{}", p.protocol.max_servo_id());
    let ids = parse_ids(a.ids.as_deref().unwrap_or(&default_ids), p.protocol).map_err(Failure::Usage)?;
    let mut client = open(p)?;
    let _ = writeln!(out, "scanning {} IDs on {} at {} baud, Protocol {}", ids.len(), p.port, p.baud, p.protocol);
    let found = scan(&mut client, &ids, Duration::from_millis(p.timeout_ms), |info| {
        let _ = writeln!(out, "{}", describe(info));
    })?;
    let garbage = client.decoder_stats().dropped_bytes;
    if found.is_empty() {
        let hint = if garbage > 0 {
            format!(
                "the port sent {garbage} bytes that are not Protocol {} packets: check the baud rate and the protocol",
                p.protocol
            )
        } else {
            "check power, wiring, baud rate and protocol".to_string()
        };
        return Err(Failure::Operation(format!("no servo answered on {}: {hint}", p.port)));
    }
    let _ = writeln!(out, "found {} servo(s)", found.len());
    Ok(())
}

fn ping(a: TargetArgs, out: &mut dyn Write) -> Result<(), Failure> {
    if is_broadcast(a.id, a.port.protocol)? {
        return Err(Failure::Usage(format!(
            "--id {BROADCAST_ID} is the broadcast ID: to find every servo, use `nbh dxl scan`"
        )));
    }
    let mut client = open(&a.port)?;
    let info = client.ping(a.id)?;
    let _ = writeln!(out, "{}", describe(&info));
    Ok(())
}

/// Resolves --addr/--reg (+ --len) to (address, length, description).
fn resolve(
    client: &mut Client<SerialTransport>,
    id: u8,
    r: &RegisterArgs,
    len: Option<u16>,
) -> Result<(u16, u16, String), Failure> {
    match (&r.reg, r.addr) {
        (Some(name), _) => {
            let model = match r.model {
                Some(m) => m,
                None => {
                    let info = client.ping(id)?;
                    Model::from_model_number(info.model_number).ok_or_else(|| {
                        Failure::Operation(format!(
                            "servo {id} has model number {}, which nbh has no control table for: use --addr",
                            info.model_number
                        ))
                    })?
                }
            };
            let spec = model.register_by_name(name).ok_or_else(|| {
                Failure::Usage(format!("{model} has no register `{name}` (names look like present_position)"))
            })?;
            let len = len.unwrap_or(u16::from(spec.size));
            Ok((spec.addr, len, format!("{} of {model}", reg_name(spec.reg))))
        }
        (None, Some(addr)) => Ok((addr, len.unwrap_or(1), format!("address {addr}"))),
        (None, None) => Err(Failure::Usage("give the register with --addr ADDRESS or --reg NAME".into())),
    }
}

fn read(a: ReadArgs, out: &mut dyn Write) -> Result<(), Failure> {
    let protocol = a.target.port.protocol;
    if is_broadcast(a.target.id, protocol)? {
        return Err(Failure::Usage(format!(
            "--id {BROADCAST_ID} is the broadcast ID, and servos do not answer a broadcast READ: give one \
             servo's ID (`nbh dxl scan` lists them)"
        )));
    }
    check_model(a.register.model, protocol)?;
    let mut client = open(&a.target.port)?;
    let (addr, len, what) = resolve(&mut client, a.target.id, &a.register, a.len)?;
    let data = client.read(a.target.id, addr, len)?;
    let _ = writeln!(out, "servo {} {what} ({len} bytes at {addr}) = {}", a.target.id, format_value(&data));
    Ok(())
}

fn write(a: WriteArgs, out: &mut dyn Write) -> Result<(), Failure> {
    let protocol = a.target.port.protocol;
    let broadcast = is_broadcast(a.target.id, protocol)?;
    check_model(a.register.model, protocol)?;
    if broadcast && a.register.reg.is_some() && a.register.model.is_none() {
        return Err(Failure::Usage(format!(
            "a broadcast write (--id {BROADCAST_ID}) by register name needs --model: there is no one servo to ask \
             for its model (or give --addr)"
        )));
    }
    let mut client = open(&a.target.port)?;
    let (addr, len, what) = resolve(&mut client, a.target.id, &a.register, a.len)?;
    let bytes = value_bytes(a.value, len).map_err(Failure::Usage)?;
    // Servos never answer a broadcast: waiting for a reply would only end in a timeout.
    let status = client.write(a.target.id, addr, &bytes, !a.no_reply && !broadcast)?;
    let _ = match status {
        _ if broadcast => writeln!(
            out,
            "broadcast (ID {BROADCAST_ID}) {what} := {} (sent to every servo; servos do not answer a broadcast)",
            a.value
        ),
        Some(error) if !error.is_ok() => {
            writeln!(out, "servo {} {what} := {} (servo reports: {error})", a.target.id, a.value)
        }
        _ => writeln!(out, "servo {} {what} := {}", a.target.id, a.value),
    };
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Wrapper {
        #[command(flatten)]
        args: DxlArgs,
    }

    fn parse(argv: &[&str]) -> Result<DxlArgs, clap::Error> {
        let mut full = vec!["dxl"];
        full.extend_from_slice(argv);
        Wrapper::try_parse_from(full).map(|w| w.args)
    }

    /// The exit code of a command; what it prints is dropped.
    fn run_with(argv: &[&str]) -> ExitCode {
        exit_code(execute(parse(argv).expect("arguments parse"), &mut std::io::sink()))
    }

    /// Runs a command and returns what it printed, or the failure.
    fn output_of(argv: &[&str]) -> Result<String, Failure> {
        let mut out = Vec::new();
        execute(parse(argv).expect("arguments parse"), &mut out)?;
        Ok(String::from_utf8_lossy(&out).into_owned())
    }

    fn usage_message(result: Result<String, Failure>) -> String {
        match result {
            Err(Failure::Usage(message)) => message,
            other => panic!("expected a usage error, got {other:?}"),
        }
    }

    /// Reply timeout for the tests against a pty emulator: a servo that answers does so in
    /// well under a millisecond of emulated time, and the test returns as soon as it has; one
    /// that does not costs the whole timeout. Generous, because machine load can keep the
    /// emulator thread off the CPU: with two busy loops on the 2-core machine (and a load
    /// average of 13–17 from other builds) the worst reply lateness measured on the pty was
    /// 194 ms; the old 5 ms timeout failed 12 runs in 30 under two busy loops.
    const TIMEOUT_MS: &str = "1000";

    #[test]
    fn a_missing_port_is_a_usage_error() {
        assert_eq!(
            run_with(&["ping", "--port", "/dev/nbh-no-such-port", "--protocol", "1", "--id", "1"]),
            ExitCode::from(2)
        );
    }

    #[test]
    fn a_servo_that_does_not_answer_is_a_failed_operation() {
        let emulator =
            PtyEmulator::spawn(&ChainConfig::uniform(Protocol::V1, Model::Rx64, 1, 1_000_000)).expect("emulator");
        let port = emulator.path().to_string();
        let base = ["--port", port.as_str(), "--protocol", "1", "--timeout-ms", TIMEOUT_MS];
        let with = |extra: &[&str], cmd: &'static str| {
            let mut v = vec![cmd];
            v.extend_from_slice(&base);
            v.extend_from_slice(extra);
            run_with(&v)
        };
        assert_eq!(with(&["--id", "1"], "ping"), ExitCode::SUCCESS);
        assert_eq!(with(&["--id", "9"], "ping"), ExitCode::from(1));
        assert_eq!(with(&["--id", "1", "--reg", "goal_position", "--value", "600"], "write"), ExitCode::SUCCESS);
        assert_eq!(with(&["--id", "1", "--reg", "present_position", "--value", "1"], "write"), ExitCode::from(1));
        assert_eq!(with(&["--id", "1", "--reg", "no_such_register"], "read"), ExitCode::from(2));
        assert_eq!(with(&["--ids", "1-3"], "scan"), ExitCode::SUCCESS);
        assert_eq!(with(&["--ids", "5-6"], "scan"), ExitCode::from(1));
    }

    #[test]
    fn a_broadcast_write_reaches_every_servo_and_waits_for_no_reply() {
        let emulator =
            PtyEmulator::spawn(&ChainConfig::uniform(Protocol::V1, Model::Rx64, 2, 1_000_000)).expect("emulator");
        let port = emulator.path().to_string();
        let base = ["--port", port.as_str(), "--protocol", "1", "--timeout-ms", TIMEOUT_MS];
        let command = |cmd: &'static str, extra: &[&'static str]| {
            let mut v = vec![cmd];
            v.extend_from_slice(&base);
            v.extend_from_slice(extra);
            output_of(&v)
        };
        let printed = command("write", &["--id", "254", "--addr", "25", "--value", "1"]).expect("broadcast write");
        assert!(printed.contains("broadcast (ID 254)") && printed.contains("do not answer"), "{printed}");
        for id in ["1", "2"] {
            let printed = command("read", &["--id", id, "--addr", "25"]).expect("read back the LED");
            assert!(printed.ends_with("= 1 (0x01)\n"), "servo {id}: {printed}");
        }
        // By name, the model must be given: no single servo can be asked for it.
        let message = usage_message(command("write", &["--id", "254", "--reg", "led", "--value", "0"]));
        assert!(message.contains("--model"), "{message}");
        command("write", &["--id", "254", "--reg", "led", "--model", "rx64", "--value", "0"]).expect("by name");
        assert!(command("read", &["--id", "2", "--addr", "25"]).expect("read").ends_with("= 0 (0x00)\n"));
        assert_eq!(
            run_with(&["write", "--port", &port, "--protocol", "1", "--id", "254", "--addr", "25", "--value", "1"]),
            ExitCode::SUCCESS
        );
    }

    #[test]
    fn a_broadcast_read_or_ping_is_refused() {
        let emulator =
            PtyEmulator::spawn(&ChainConfig::uniform(Protocol::V1, Model::Rx64, 2, 1_000_000)).expect("emulator");
        let port = emulator.path();
        let read =
            ["read", "--port", port, "--protocol", "1", "--timeout-ms", TIMEOUT_MS, "--id", "254", "--addr", "36"];
        assert_eq!(run_with(&read), ExitCode::from(2));
        let message = usage_message(output_of(&read));
        assert!(message.contains("broadcast") && message.contains("nbh dxl scan"), "{message}");
        let message = usage_message(output_of(&["ping", "--port", port, "--protocol", "1", "--id", "254"]));
        assert!(message.contains("broadcast") && message.contains("nbh dxl scan"), "{message}");
        // 253 is a servo ID on 1.0, not on 2.0.
        let message = usage_message(output_of(&["ping", "--port", port, "--protocol", "2", "--id", "253"]));
        assert!(message.contains("0–252"), "{message}");
    }

    #[test]
    fn timeout_and_baud_out_of_range_are_rejected_by_the_parser() {
        let ping = |extra: &[&str]| {
            let mut v = vec!["ping", "--port", "/dev/null", "--protocol", "1", "--id", "1"];
            v.extend_from_slice(extra);
            parse(&v).map(|_| ()).map_err(|e| e.to_string())
        };
        for (arg, bad, range) in [
            ("--timeout-ms", "0", "1..=10000"),
            ("--timeout-ms", "10001", "1..=10000"),
            ("--baud", "9599", "9600..=4500000"),
            ("--baud", "5000000", "9600..=4500000"),
        ] {
            let error = ping(&[arg, bad]).expect_err("out of range");
            assert!(error.contains(range), "{arg} {bad}: {error}");
        }
        for (arg, good) in [("--timeout-ms", "1"), ("--timeout-ms", "10000"), ("--baud", "9600"), ("--baud", "4500000")]
        {
            assert!(ping(&[arg, good]).is_ok(), "{arg} {good}");
        }
        assert!(parse(&["emulate", "--protocol", "1", "--baud", "300"]).is_err());
        assert!(parse(&["ping", "--port", "/dev/null", "--protocol", "1", "--id", "255"]).is_err());
    }

    #[test]
    fn a_model_of_the_other_protocol_is_refused_up_front() {
        // The port does not exist: the model is refused before the port is opened.
        let port = "/dev/nbh-no-such-port";
        for command in [
            vec!["read", "--port", port, "--protocol", "2", "--id", "1", "--model", "rx64", "--reg", "goal_position"],
            vec![
                "write",
                "--port",
                port,
                "--protocol",
                "2",
                "--id",
                "1",
                "--model",
                "rx64",
                "--addr",
                "30",
                "--value",
                "1",
            ],
            vec!["read", "--port", port, "--protocol", "1", "--id", "1", "--model", "xm430", "--reg", "led"],
        ] {
            let message = usage_message(output_of(&command));
            assert!(message.contains("speaks Protocol") && message.contains("--model"), "{command:?}: {message}");
        }
        let message = usage_message(output_of(&[
            "read",
            "--port",
            port,
            "--protocol",
            "2",
            "--id",
            "1",
            "--model",
            "rx64",
            "--addr",
            "30",
        ]));
        assert!(message.contains("RX-64 speaks Protocol 1.0, not Protocol 2.0"), "{message}");
        let message = usage_message(output_of(&["emulate", "--protocol", "2", "--model", "rx64"]));
        assert!(message.contains("RX-64 speaks Protocol 1.0, not Protocol 2.0"), "{message}");
    }

    #[test]
    fn the_sensor_board_options_are_bounded_and_checked_up_front() {
        let parsed = parse(&["emulate", "--protocol", "1", "--imu-id", "200", "--imu-tilt", "-10,5.5"]).expect("parse");
        let DxlCommand::Emulate(a) = parsed.command else { panic!("emulate") };
        assert_eq!((a.imu_id, a.imu_tilt), (Some(200), Some(Tilt { pitch: -10.0, roll: 5.5 })));
        assert!(
            parse(&["emulate", "--protocol", "1", "--imu-id", "253"]).is_err_and(|e| e.to_string().contains("0..=252"))
        );
        for bad in ["91,0", "0", "x,1", "0,-90.5"] {
            let e = parse(&["emulate", "--protocol", "1", "--imu-id", "200", "--imu-tilt", bad]).err().expect(bad);
            assert!(e.to_string().contains("PITCH,ROLL"), "{bad}: {e}");
        }
        assert!(parse(&["emulate", "--protocol", "1", "--imu-tilt", "1,1"]).is_err(), "a tilt needs a board");
        // A board at a servo's ID is refused before the pty is made.
        let message = usage_message(output_of(&["emulate", "--protocol", "1", "--servos", "20", "--imu-id", "7"]));
        assert!(message.contains("ID 7 is also a servo's"), "{message}");
    }

    #[test]
    fn bad_fault_specs_are_rejected_by_the_parser() {
        let parsed = Wrapper::try_parse_from(["dxl", "emulate", "--protocol", "1", "--faults", "corrupt=7"]);
        assert!(parsed.is_err_and(|e| e.to_string().contains("rate")));
    }
}
