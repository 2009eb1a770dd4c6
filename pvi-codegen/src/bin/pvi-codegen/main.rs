//! The `pvi-codegen` command line: `generate`, `check`, `verify`, `scaling`,
//! `fuzz-spec`, `fuzz`.
//!
//! Exit codes: 0 success; 1 the job ran and failed (a spec refused or
//! unreadable, `verify`: the solver disagrees with Clarabel or the run was
//! weak, `fuzz`: a case failed); 2 a usage error, in one line; 3 the tool itself could not run
//! (the harness of `verify` or `fuzz` does not build or run).

mod fuzz;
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
        Command::Generate {
            spec,
            output,
            c_api,
        } => generate(&spec, output.as_deref(), c_api.as_deref()),
        Command::Check { spec } => check(&spec),
        Command::Verify(args) => verify::verify(args),
        Command::Scaling(args) => scaling::scaling(args),
        Command::FuzzSpec(args) => fuzz_spec(args),
        Command::Fuzz(args) => fuzz::fuzz(args),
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

fn generate(
    spec: &std::path::Path,
    output: Option<&std::path::Path>,
    c_api: Option<&std::path::Path>,
) -> Result<ExitCode, String> {
    let problem = pvi_codegen::load(spec).map_err(|e| e.to_string())?;
    if let Some(dir) = c_api {
        pvi_codegen::c_api::write_c_api(&problem, dir).map_err(|e| e.to_string())?;
        eprintln!(
            "wrote {}: the C API crate of `{}` (cargo build --release there; header include/{}.h)",
            dir.display(),
            problem.name,
            problem.name
        );
    }
    let Some(output) = output else {
        return Ok(ExitCode::SUCCESS);
    };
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

/// `pvi-codegen fuzz-spec`: exit 1 when any input panicked, with the first ones shown.
fn fuzz_spec(args: pvi_codegen::command_line::FuzzSpecArgs) -> Result<ExitCode, String> {
    let mut seeds = Vec::with_capacity(args.specs.len());
    for path in &args.specs {
        seeds.push(std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?);
    }
    // a caught panic is a finding, reported below, not a message per input
    std::panic::set_hook(Box::new(|_| {}));
    let cases = usize::try_from(args.cases).map_err(|e| e.to_string())?;
    let step = cases.div_ceil(10).max(1);
    let total =
        pvi_codegen::spec_fuzz::campaign(&seeds, cases, args.seed, args.kind, &mut |done, r| {
            if done % step == 0 || done == cases {
                progress(&format!(
                    "fuzz-spec: {done} / {cases} inputs, {} panics",
                    r.panics.len()
                ));
            }
        });
    let _ = std::panic::take_hook();
    print_out(&format!("{total}\n"));
    if total.panics.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    for text in total.panics.iter().take(3) {
        eprintln!("panicked on:\n{text}\n");
    }
    Ok(ExitCode::from(FAILED))
}
