//! Value parsers shared by the `nbh` subcommands, so every command says the same about a bad
//! argument.

use std::io::IsTerminal;
use std::process::ExitCode;

use crate::teams::TeamName;

/// Diagnostics in colour when stderr is a terminal and `NO_COLOR` is not set.
pub fn diagnostic_color() -> nbh_compiler::diagnostics::Color {
    if std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none() {
        nbh_compiler::diagnostics::Color::Always
    } else {
        nbh_compiler::diagnostics::Color::Never
    }
}

/// A team argument (`--home`, `--away`): a compiled team's name, or a path of `.nbh` files
/// (`DIR`, files, or `PATH:Program`) checked and built for the interpreter before any game. Says
/// which program of which files plays; on failure prints why (the compiler's diagnostics for a
/// program with errors) and gives the exit status: 1 for a program that does not check or cannot
/// play, 2 for an unreadable path or an unknown team.
pub fn team(arg: &str, side: &str) -> Result<TeamName, ExitCode> {
    // A compiled team's name wins over a directory of that name (`./nimbro` names the directory).
    if let Ok(team) = TeamName::parse(arg) {
        return Ok(team);
    }
    if !nbh_interp::Source::looks_like_path(arg) {
        return TeamName::parse(arg).map_err(|e| {
            eprintln!("error: {e}, or a path to a team's `.nbh` files (a directory, or `PATH:Program`)");
            ExitCode::from(2)
        });
    }
    match TeamName::load(&nbh_interp::Source::parse(arg), diagnostic_color()) {
        Ok((team, loaded)) => {
            eprint!("{}", loaded.warnings);
            let files = loaded.files.len();
            println!(
                "{side}: team `{}` = program `{}` of `{arg}` ({files} file{}), interpreted",
                team.name(),
                loaded.program,
                if files == 1 { "" } else { "s" }
            );
            Ok(team)
        }
        Err(failure) => {
            eprintln!("{}", failure.message().trim_end());
            eprintln!("error: the {side} team `{arg}` cannot play");
            Err(ExitCode::from(failure.exit_code()))
        }
    }
}

/// A seed: a whole number from 0 to 2⁶⁴ − 1. Negative and fractional values get a message that
/// says what a seed is, not clap's "unexpected argument '-1'".
pub fn parse_seed(text: &str) -> Result<u64, String> {
    text.trim().parse::<u64>().map_err(|_| {
        format!("a seed is a whole number from 0 to {}, not `{text}` (the same seed plays the same game)", u64::MAX)
    })
}

#[cfg(test)]
mod tests {
    use super::parse_seed;

    #[test]
    fn seeds_are_unsigned_whole_numbers() {
        assert_eq!(parse_seed("0"), Ok(0));
        assert_eq!(parse_seed("18446744073709551615"), Ok(u64::MAX));
        for bad in ["-1", "1.5", "", "x", "18446744073709551616"] {
            let e = parse_seed(bad).unwrap_err();
            assert!(e.contains("whole number from 0") && e.contains(&format!("`{bad}`")), "{e}");
        }
    }
}
