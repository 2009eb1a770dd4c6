//! `pvi-codegen verify`: the generated solver against Clarabel, in a harness crate.

use crate::{flag_value, instance_count, USAGE};
use pvi_codegen::harness::{self, Mode};
use std::process::{Command, ExitCode};

/// Generates the solver for SPEC, builds it in a harness crate and checks it
/// against Clarabel on random or user instances (`pvi_codegen::verify`).
pub(crate) fn verify(args: &[String]) -> Result<ExitCode, String> {
    let (mut spec, mut count, mut seed, mut params, mut out, mut perturb) =
        (None, 1000usize, 1u64, None, None, false);
    let mut allow_weak = false;
    let mut mutation = None;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--instances" => count = instance_count(flag_value(args, &mut i, "--instances")?)?,
            "--seed" => {
                seed = flag_value(args, &mut i, "--seed")?
                    .parse()
                    .map_err(|_| "--seed: expected an integer")?
            }
            "--params" => params = Some(flag_value(args, &mut i, "--params")?.to_owned()),
            "--out" => out = Some(flag_value(args, &mut i, "--out")?.to_owned()),
            "--allow-weak" => allow_weak = true,
            // Test-only: perturb one emitted constant (Q[0][0] by 1 %) to show that a wrong solver is caught.
            "--perturb-constant" => perturb = true,
            // Test-only: plant a fault in the emitted solver (`pvi_codegen::Mutation`).
            "--mutate" => {
                let name = flag_value(args, &mut i, "--mutate")?;
                mutation = Some(pvi_codegen::Mutation::parse(name).ok_or(format!(
                    "--mutate: `{name}` is not one of kernel-sign, multiplier-scale, dropped-refinement"
                ))?);
            }
            flag if flag.starts_with("--") => {
                return Err(format!("unknown argument `{flag}`; {USAGE}"))
            }
            path if spec.is_none() => spec = Some(path.to_owned()),
            extra => return Err(format!("unexpected argument `{extra}`; {USAGE}")),
        }
        i += 1;
    }
    let spec = spec.ok_or(format!("`verify` needs a SPEC; {USAGE}"))?;
    let mut problem = pvi_codegen::load(&spec).map_err(|e| e.to_string())?;
    if let Some(path) = &params {
        std::fs::metadata(path).map_err(|e| format!("{path}: {e}"))?;
    }
    if perturb {
        problem.state_weight[0][0] *= 1.01;
    }
    problem.settings.mutation = mutation;
    let generated = pvi_codegen::generate(&problem);
    eprintln!(
        "verify {}: building the generated solver (release, cached in {})",
        problem.name,
        harness::harness_dir().display()
    );
    let built = harness::build(&problem.name, &generated.source, Mode::Verify)?;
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
    eprintln!(
        "verify {}: {} instances against Clarabel",
        problem.name,
        params
            .as_ref()
            .map_or(count.to_string(), |p| format!("the instances of {p}"))
    );
    let output = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("running the harness: {e}"))?;
    let report = String::from_utf8_lossy(&output.stdout).into_owned();
    print!("{report}");
    if let Some(path) = &out {
        std::fs::write(path, &report).map_err(|e| format!("{path}: {e}"))?;
    }
    match output.status.code() {
        Some(0) => Ok(ExitCode::SUCCESS),
        Some(1) => {
            eprintln!("verify {}: instances disagree with Clarabel", problem.name);
            Ok(ExitCode::FAILURE)
        }
        Some(3) => {
            eprintln!(
                "verify {}: the instances agree but did not exercise what the spec has (see the coverage lines)",
                problem.name
            );
            Ok(ExitCode::FAILURE)
        }
        // The harness printed its one-line error (a malformed params file names entry and field).
        _ => Ok(ExitCode::FAILURE),
    }
}
