//! `pvi-codegen fuzz SPEC --cases N --seed S`: hostile parameter sets
//! through SPEC's generated solver, in a harness crate
//! (`pvi_codegen::verify::fuzz`).

use crate::{print_out, progress, COULD_NOT_RUN, FAILED};
use pvi_codegen::command_line::FuzzArgs;
use pvi_codegen::harness::{self, Mode};
use std::process::{Command, ExitCode, Stdio};

/// Builds SPEC's solver in a harness crate and runs the cases there;
/// exit 1 when any case failed.
pub(crate) fn fuzz(args: FuzzArgs) -> Result<ExitCode, String> {
    let problem = pvi_codegen::load(&args.spec).map_err(|e| e.to_string())?;
    let generated = pvi_codegen::generate(&problem);
    progress(&format!(
        "fuzz {}: building the generated solver (release, cached in {})",
        problem.name,
        harness::harness_dir().display()
    ));
    let built = match harness::build(&problem.name, &generated.source, Mode::Fuzz) {
        Ok(built) => built,
        Err(e) => {
            eprintln!("error: the harness does not build: {e}");
            return Ok(ExitCode::from(COULD_NOT_RUN));
        }
    };
    let spec = std::fs::canonicalize(&args.spec).map_err(|e| format!("{}: {e}", args.spec))?;
    let output = Command::new(&built.binary)
        .arg(&spec)
        .arg(args.cases.to_string())
        .arg(args.seed.to_string())
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("running the harness: {e}"))?;
    print_out(&String::from_utf8_lossy(&output.stdout));
    match output.status.code() {
        Some(0) => Ok(ExitCode::SUCCESS),
        Some(1) => {
            eprintln!("fuzz {}: some cases failed (listed above)", problem.name);
            Ok(ExitCode::from(FAILED))
        }
        _ => Ok(ExitCode::from(COULD_NOT_RUN)),
    }
}
