//! `nbh dxl ...`: Dynamixel tools for humans (issue 4), like a small Dynamixel Wizard.
//!
//! - `emulate`: serve an emulated servo chain on a pty (first line `pty: <path>`) until
//!   interrupted.
//! - `scan`: list the servos on a port with model and firmware.
//! - `ping`, `read`, `write`: single servos and registers.
//!
//! Exit codes: 0 success, 1 the operation failed (no answer, refused), 2 usage or I/O error
//! (bad arguments, port missing or busy).

use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use clap::{Args, Subcommand};
use nbh_hal::dxl::cli::{describe, format_value, interrupt_flag, parse_ids, parse_value, scan, value_bytes};
use nbh_hal::dxl::control_table::reg_name;
use nbh_hal::dxl::emulator::{ChainConfig, FaultConfig, PtyEmulator, ServoSpec};
use nbh_hal::dxl::{Client, ClientError, Model, Protocol, SerialTransport};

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
    /// Baud rate the servos are set to; wire time is charged at this rate.
    #[arg(long, default_value_t = 1_000_000)]
    baud: u32,
    /// Initial Return Delay Time (2 µs units); default is the factory 250.
    #[arg(long)]
    return_delay: Option<u8>,
    /// Faults: `drop=RATE,corrupt=RATE,silent=ID+ID,error=ID:overheating+overload,seed=N`.
    #[arg(long, value_parser = FaultConfig::parse)]
    faults: Option<FaultConfig>,
}

#[derive(Args)]
struct PortArgs {
    /// Serial port, e.g. /dev/ttyUSB0 (or the pty printed by `nbh dxl emulate`).
    #[arg(long)]
    port: String,
    /// Baud rate.
    #[arg(long, default_value_t = 1_000_000)]
    baud: u32,
    /// Protocol: 1 or 2.
    #[arg(long, value_parser = Protocol::parse)]
    protocol: Protocol,
    /// Reply timeout beyond wire time, ms (USB adapters need ~16 unless their latency timer is lowered).
    #[arg(long, default_value_t = 40)]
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
    /// Servo ID.
    #[arg(long)]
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
    let result = match args.command {
        DxlCommand::Emulate(a) => emulate(a),
        DxlCommand::Scan(a) => run_scan(a),
        DxlCommand::Ping(a) => ping(a),
        DxlCommand::Read(a) => read(a),
        DxlCommand::Write(a) => write(a),
    };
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

fn emulate(a: EmulateArgs) -> Result<(), Failure> {
    let model = a.model.unwrap_or(match a.protocol {
        Protocol::V1 => Model::Rx64,
        Protocol::V2 => Model::Xm430,
    });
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
        ..ChainConfig::uniform(a.protocol, model, 1, a.baud)
    };
    let interrupted = interrupt_flag();
    let emulator = PtyEmulator::spawn(&config).map_err(Failure::Usage)?;
    // A client may close our stdout after reading the first line: never panic on that.
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "pty: {}", emulator.path());
    let _ = writeln!(
        out,
        "serving {} × {} (IDs {}) on Protocol {} at {} baud; Ctrl-C stops",
        config.servos.len(),
        model,
        summarize_ids(&ids),
        a.protocol,
        a.baud
    );
    let _ = out.flush();
    drop(out);
    while !interrupted.load(Ordering::SeqCst) && !emulator.is_finished() {
        std::thread::sleep(Duration::from_millis(50));
    }
    let stats = emulator.stop().map_err(Failure::Usage)?;
    eprintln!(
        "stopped: {} instructions, {} replies, {} dropped, {} corrupted bytes, {} bad packets",
        stats.instructions, stats.replies, stats.dropped_replies, stats.corrupted_bytes, stats.bad_packets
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

fn run_scan(a: ScanArgs) -> Result<(), Failure> {
    let p = &a.port;
    let default_ids = format!("0-{}", p.protocol.max_servo_id());
    let ids = parse_ids(a.ids.as_deref().unwrap_or(&default_ids), p.protocol).map_err(Failure::Usage)?;
    let mut client = open(p)?;
    println!("scanning {} IDs on {} at {} baud, Protocol {}", ids.len(), p.port, p.baud, p.protocol);
    let found = scan(&mut client, &ids, Duration::from_millis(p.timeout_ms), |info| println!("{}", describe(info)))?;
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
    println!("found {} servo(s)", found.len());
    Ok(())
}

fn ping(a: TargetArgs) -> Result<(), Failure> {
    let mut client = open(&a.port)?;
    let info = client.ping(a.id)?;
    println!("{}", describe(&info));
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

fn read(a: ReadArgs) -> Result<(), Failure> {
    let mut client = open(&a.target.port)?;
    let (addr, len, what) = resolve(&mut client, a.target.id, &a.register, a.len)?;
    let data = client.read(a.target.id, addr, len)?;
    println!("servo {} {what} ({len} bytes at {addr}) = {}", a.target.id, format_value(&data));
    Ok(())
}

fn write(a: WriteArgs) -> Result<(), Failure> {
    let mut client = open(&a.target.port)?;
    let (addr, len, what) = resolve(&mut client, a.target.id, &a.register, a.len)?;
    let bytes = value_bytes(a.value, len).map_err(Failure::Usage)?;
    let status = client.write(a.target.id, addr, &bytes, !a.no_reply)?;
    match status {
        Some(error) if !error.is_ok() => {
            println!("servo {} {what} := {} (servo reports: {error})", a.target.id, a.value)
        }
        _ => println!("servo {} {what} := {}", a.target.id, a.value),
    }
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

    fn run_with(argv: &[&str]) -> ExitCode {
        let mut full = vec!["dxl"];
        full.extend_from_slice(argv);
        run(Wrapper::try_parse_from(full).expect("arguments parse").args)
    }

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
        let base = ["--port", port.as_str(), "--protocol", "1", "--timeout-ms", "5"];
        let with = |extra: &[&'static str], cmd: &'static str| {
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
    fn bad_fault_specs_are_rejected_by_the_parser() {
        let parsed = Wrapper::try_parse_from(["dxl", "emulate", "--protocol", "1", "--faults", "corrupt=7"]);
        assert!(parsed.is_err_and(|e| e.to_string().contains("rate")));
    }
}
