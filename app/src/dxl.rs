//! `nbh dxl ...`: Dynamixel tools for humans (issue 4).

use std::process::ExitCode;

use clap::Args;

#[derive(Args)]
pub struct DxlArgs {}

pub fn run(_args: DxlArgs) -> ExitCode {
    eprintln!("error: `nbh dxl` is not built yet");
    ExitCode::from(2)
}
