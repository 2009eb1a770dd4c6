//! `pvi-codegen generate SPEC -o FILE`, `pvi-codegen check SPEC`,
//! `pvi-codegen verify SPEC [...]` and `pvi-codegen scaling [...]`.

use pvi_codegen::harness::{self, Mode};
use std::process::{Command, ExitCode};
use std::time::Instant;

const USAGE: &str = "usage: pvi-codegen generate SPEC -o FILE | pvi-codegen check SPEC | pvi-codegen verify SPEC [--instances N] [--seed S] [--params FILE] [--out REPORT] | pvi-codegen scaling [--horizons 5,10,20,40] [--instances N] [--ordering auto|min_degree|stagewise|schur|range_space] [--code auto|unrolled|looped]";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// `--instances`: a positive integer.
fn instance_count(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("--instances: `{text}` is not a positive integer")),
    }
}

fn flag_value<'a>(args: &'a [String], i: &mut usize, flag: &str) -> Result<&'a str, String> {
    *i += 1;
    args.get(*i)
        .map(String::as_str)
        .ok_or(format!("{flag} needs a value"))
}

fn run(args: &[String]) -> Result<ExitCode, String> {
    match args.first().map(String::as_str) {
        Some("check") => {
            let [_, spec] = args else {
                return Err(format!("`check` takes one spec path; {USAGE}"));
            };
            let problem = pvi_codegen::load(spec).map_err(|e| e.to_string())?;
            println!("{}", pvi_codegen::generate(&problem).summary);
            Ok(ExitCode::SUCCESS)
        }
        Some("generate") => {
            let (spec, out) = match args {
                [_, spec, flag, out] if flag == "-o" || flag == "--output" => (spec, out),
                [_, flag, out, spec] if flag == "-o" || flag == "--output" => (spec, out),
                _ => return Err(format!("`generate` takes SPEC -o FILE; {USAGE}")),
            };
            let problem = pvi_codegen::load(spec).map_err(|e| e.to_string())?;
            let generated = pvi_codegen::generate(&problem);
            pvi_codegen::write_if_changed(std::path::Path::new(out), &generated.source)
                .map_err(|e| e.to_string())?;
            let first = generated.summary.to_string();
            eprintln!("wrote {out}: {}", first.lines().next().unwrap_or_default());
            Ok(ExitCode::SUCCESS)
        }
        Some("verify") => verify(&args[1..]),
        Some("scaling") => scaling(&args[1..]),
        Some("-h" | "--help") => {
            println!("{USAGE}");
            Ok(ExitCode::SUCCESS)
        }
        Some(other) => Err(format!("unknown command `{other}`; {USAGE}")),
        None => Err(USAGE.to_owned()),
    }
}

/// Generates the solver for SPEC, builds it in a harness crate and checks it
/// against Clarabel on random or user instances (`pvi_codegen::verify`).
fn verify(args: &[String]) -> Result<ExitCode, String> {
    let (mut spec, mut count, mut seed, mut params, mut out, mut perturb) =
        (None, 1000usize, 1u64, None, None, false);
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
            // Test-only: perturb one emitted constant (Q[0][0] by 1 %) to show that a wrong solver is caught.
            "--perturb-constant" => perturb = true,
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
        // The harness printed its one-line error (a malformed params file names entry and field).
        _ => Ok(ExitCode::FAILURE),
    }
}

/// The Panda QP family at several horizons: generation time, generated lines,
/// compile time and solve time, as a table.
fn scaling(args: &[String]) -> Result<ExitCode, String> {
    let (mut horizons, mut count) = (vec![5usize, 10, 20, 40], 900usize);
    let mut ordering = "auto".to_owned();
    let mut code = "auto".to_owned();
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--horizons" => {
                horizons = flag_value(args, &mut i, "--horizons")?
                    .split(',')
                    .map(|h| {
                        h.trim()
                            .parse::<usize>()
                            .map_err(|_| format!("--horizons: `{h}` is not a horizon"))
                    })
                    .collect::<Result<_, _>>()?
            }
            "--instances" => count = instance_count(flag_value(args, &mut i, "--instances")?)?,
            "--ordering" => {
                ordering = flag_value(args, &mut i, "--ordering")?.to_owned();
                if pvi_codegen::OrderingChoice::parse(&ordering).is_none() {
                    return Err(format!(
                        "--ordering: `{ordering}` is not one of auto, min_degree, stagewise, schur, range_space"
                    ));
                }
            }
            "--code" => {
                code = flag_value(args, &mut i, "--code")?.to_owned();
                if pvi_codegen::CodeChoice::parse(&code).is_none() {
                    return Err(format!(
                        "--code: `{code}` is not one of auto, unrolled, looped"
                    ));
                }
            }
            other => return Err(format!("unknown argument `{other}`; {USAGE}")),
        }
        i += 1;
    }
    let dir = harness::harness_dir().join("specs");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    println!("| N | strategy | code | generation [ms] | lines | nnz(L) | compile [s] | solve median [us] | p99 [us] | iterations (median) | median, rows cut at none / some / all stages [us] |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut base = None;
    let mut rows = Vec::with_capacity(horizons.len());
    for n in horizons {
        let name = format!("panda_scaling_{n}");
        let text = format!("name = \"{name}\"\nhorizon = {n}\nstates = 6\ninputs = 3\n\n[cost]\nstate = [1, 1, 1, 1, 1, 1]\ninput = [0.1, 0.1, 0.1]\n\n[constraints]\nstate_rows = 1\n\n[solver]\nordering = \"{ordering}\"\ncode = \"{code}\"\n");
        let spec = dir.join(format!("{name}.toml"));
        std::fs::write(&spec, &text).map_err(|e| format!("{}: {e}", spec.display()))?;
        let problem = pvi_codegen::parse_spec(&text, &spec.display().to_string())
            .map_err(|e| e.to_string())?;
        let start = Instant::now();
        let generated = pvi_codegen::generate(&problem);
        let gen_ms = start.elapsed().as_secs_f64() * 1e3;
        if base.is_none() {
            // Compile the shared dependencies once, so that compile times are the solver's own.
            harness::build(&name, &generated.source, Mode::Timing)?;
            std::fs::write(
                harness::harness_dir().join(format!("{name}-timing/src/solver.rs")),
                format!("{}\n", generated.source),
            )
            .map_err(|e| e.to_string())?;
            base = Some(());
        }
        // each horizon's own crate, for its compile time
        let built = harness::build(&name, &generated.source, Mode::Timing)?;
        rows.push((n, name, spec, generated, gen_ms, built.build_seconds));
    }
    // one binary times every horizon, interleaved (`verify::timing::timing_main`)
    let modules: Vec<(&str, &str)> = rows
        .iter()
        .map(|(_, name, _, g, _, _)| (name.as_str(), g.source.as_str()))
        .collect();
    let timing = harness::build_many("panda_scaling-timing", &modules, Mode::Timing)?;
    let out = Command::new(&timing.binary)
        .arg(count.to_string())
        .args(rows.iter().map(|(_, _, spec, _, _, _)| spec))
        .output()
        .map_err(|e| format!("running the harness: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "the timing harness failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut lines = stdout.lines();
    for (n, _, _, generated, gen_ms, build_seconds) in &rows {
        let fields: Vec<&str> = lines.next().unwrap_or("").split_whitespace().collect();
        let s = &generated.summary;
        let mode = s.code.split([' ', ',']).next().unwrap_or(s.code);
        let auto = if s.code.contains("auto") {
            " (auto)"
        } else {
            ""
        };
        println!(
            "| {n} | {} | {mode}{auto} | {gen_ms:.0} | {} | {} | {build_seconds:.1} | {} | {} | {} | {} / {} / {} |",
            s.strategy,
            generated.source.lines().count(),
            s.factor_nonzeros,
            fields.first().unwrap_or(&"?"),
            fields.get(1).unwrap_or(&"?"),
            fields.get(2).unwrap_or(&"?"),
            fields.get(3).unwrap_or(&"?"),
            fields.get(4).unwrap_or(&"?"),
            fields.get(5).unwrap_or(&"?")
        );
    }
    Ok(ExitCode::SUCCESS)
}
