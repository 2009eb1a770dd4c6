//! `pvi-codegen verify`: the generated solver against Clarabel, in a harness crate.

use crate::{print_out, progress, FAILED};
use pvi_codegen::command_line::VerifyArgs;
use pvi_codegen::harness::{self, Mode};
use std::process::{Command, ExitCode};

/// Generates the solver for SPEC, builds it in a harness crate and checks it
/// against Clarabel on random or user instances (`pvi_codegen::verify`).
pub(crate) fn verify(args: VerifyArgs) -> Result<ExitCode, String> {
    let VerifyArgs {
        spec,
        instances: count,
        seed,
        params,
        out,
        allow_weak,
        perturb_constant: perturb,
        mutate,
    } = args;
    let mutation = mutate.as_deref().and_then(pvi_codegen::Mutation::parse);
    let mut problem = pvi_codegen::load(&spec).map_err(|e| e.to_string())?;
    if let Some(path) = &params {
        std::fs::metadata(path).map_err(|e| format!("{path}: {e}"))?;
    }
    if perturb {
        problem.state_weight[0][0] *= 1.01;
    }
    problem.settings.mutation = mutation;
    let generated = pvi_codegen::generate(&problem);
    progress(&format!(
        "verify {}: building the generated solver (release, cached in {})",
        problem.name,
        harness::harness_dir().display()
    ));
    let built = match harness::build(&problem.name, &generated.source, Mode::Verify) {
        Ok(built) => built,
        Err(e) => {
            eprintln!("error: the harness does not build: {e}");
            return Ok(ExitCode::from(crate::COULD_NOT_RUN));
        }
    };
    let spec_abs = std::fs::canonicalize(&spec).map_err(|e| format!("{spec}: {e}"))?;
    let mut cmd = Command::new(&built.binary);
    cmd.arg(&spec_abs)
        .arg(count.to_string())
        .arg(seed.to_string());
    if let Some(path) = &params {
        cmd.arg(std::fs::canonicalize(path).map_err(|e| format!("{path}: {e}"))?);
    }
    if allow_weak {
        cmd.arg("--allow-weak");
    }
    progress(&format!(
        "verify {}: {} instances against Clarabel",
        problem.name,
        params
            .as_ref()
            .map_or(count.to_string(), |p| format!("the instances of {p}"))
    ));
    let output = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("running the harness: {e}"))?;
    let report = String::from_utf8_lossy(&output.stdout).into_owned();
    print_out(&report);
    if let Some(path) = &out {
        std::fs::write(path, &report).map_err(|e| format!("{path}: {e}"))?;
    }
    match output.status.code() {
        Some(0) => Ok(ExitCode::SUCCESS),
        Some(1) => {
            eprintln!("verify {}: instances disagree with Clarabel", problem.name);
            Ok(ExitCode::from(FAILED))
        }
        Some(3) => {
            eprintln!(
                "verify {}: the instances agree but did not exercise what the spec has (see the coverage lines)",
                problem.name
            );
            Ok(ExitCode::from(FAILED))
        }
        // The harness printed its one-line error (a malformed params file names entry and field).
        _ => Ok(ExitCode::from(crate::COULD_NOT_RUN)),
    }
}
