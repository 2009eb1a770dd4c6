//! The `pvi-codegen` command line: `generate`, `check`, `verify`, `scaling`.
//!
//! Exit codes: 0 success; 1 the job ran and failed (a spec refused or
//! unreadable, `verify`: the solver disagrees with Clarabel or the run was
//! weak); 2 a usage error, in one line; 3 the tool itself could not run
//! (`verify`'s harness does not build or run).

mod scaling;
mod terminal;
mod verify;

use clap::Parser;
use pvi_codegen::command_line::{Cli, Command};
use std::process::ExitCode;
use terminal::usage;
pub(crate) use terminal::{print_out, progress};

/// The job ran and failed.
pub(crate) const FAILED: u8 = 1;
/// The tool could not run.
pub(crate) const COULD_NOT_RUN: u8 = 3;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage(&e),
    };
    let result = match cli.command {
        Command::Generate { spec, output } => generate(&spec, &output),
        Command::Check { spec } => check(&spec),
        Command::Verify(args) => verify::verify(args),
        Command::Scaling(args) => scaling::scaling(args),
    };
    match result {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::from(FAILED)
        }
    }
}

fn check(spec: &std::path::Path) -> Result<ExitCode, String> {
    let problem = pvi_codegen::load(spec).map_err(|e| e.to_string())?;
    print_out(&format!("{}\n", pvi_codegen::generate(&problem).summary));
    Ok(ExitCode::SUCCESS)
}

fn generate(spec: &std::path::Path, output: &std::path::Path) -> Result<ExitCode, String> {
    let problem = pvi_codegen::load(spec).map_err(|e| e.to_string())?;
    let generated = pvi_codegen::generate(&problem);
    if output.as_os_str() == "-" {
        print_out(&generated.source);
        return Ok(ExitCode::SUCCESS);
    }
    pvi_codegen::write_if_changed(output, &generated.source).map_err(|e| e.to_string())?;
    let first = generated.summary.to_string();
    eprintln!(
        "wrote {}: {}",
        output.display(),
        first.lines().next().unwrap_or_default()
    );
    Ok(ExitCode::SUCCESS)
}
