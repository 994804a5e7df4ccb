//! `piezogrip`: the command-line front end.
//!
//! `main → run → ExitCode`, as ripgrep: flags are parsed into domain objects in one place
//! ([`args`]), each command lives in [`cmd`], and only this binary does I/O or uses `anyhow`.
//! Exit codes: 0 success, 1 a failure of the computation (an unstable loop, no feasible gains),
//! 2 a usage error (a bad flag, expression or file), never a panic.
#![forbid(unsafe_code)]

mod args;
mod cmd;
mod cost;
mod error;
mod input;
mod output;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match args::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version are not errors.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // The dashboard and the virtual gripper shut down on Ctrl-C themselves (the latter so that
    // its emulator, with --pil, is killed).
    if !matches!(
        cli.command,
        args::Command::Dashboard(_) | args::Command::Virtual(_)
    ) {
        output::install_signal_cleanup();
    }
    match cmd::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            output::note(format_args!("error: {}", e.message()));
            ExitCode::from(e.code())
        }
    }
}
