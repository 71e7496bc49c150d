//! Runs the demo program in real time on the wall-clock driver and prints the jitter report:
//! `cargo run --release -p nbh-runtime --example wall_clock -- [TICKS] [--no-rt]`
//! (default 500 ticks = 6 s at 12 ms). Without root or CAP_SYS_NICE / CAP_IPC_LOCK it warns and
//! runs with the normal scheduler.

use std::process::ExitCode;

use nbh_runtime::clock::{RtOptions, SystemClock, WallClockDriver};
use nbh_runtime::demo::{DEMO_SCHEMA, DemoPlant, DemoProgram};
use nbh_runtime::trace::TraceRecorder;

fn main() -> ExitCode {
    let mut ticks = 500_u64;
    let mut rt = RtOptions::default();
    for arg in std::env::args().skip(1) {
        match arg.as_str() {
            "--no-rt" => rt = RtOptions::none(),
            n => match n.parse() {
                Ok(t) => ticks = t,
                Err(_) => {
                    eprintln!(
                        "error: `{n}` is neither a tick count nor `--no-rt`\n  usage: wall_clock [TICKS] [--no-rt]"
                    );
                    return ExitCode::FAILURE;
                }
            },
        }
    }
    let mut rec = match TraceRecorder::new(&DEMO_SCHEMA, ticks) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut driver = WallClockDriver::<DemoProgram, _>::new(SystemClock, &rt);
    let status = driver.realtime();
    println!("SCHED_FIFO: {}, memory locked: {}", status.sched_fifo, status.memory_locked);
    let report = driver.run(&mut DemoProgram::new(), &mut DemoPlant::new(), ticks, Some(&mut rec));
    println!("{} ticks at 12 ms, {} faults", report.ticks, report.faults);
    println!("{}", driver.report());
    ExitCode::SUCCESS
}
