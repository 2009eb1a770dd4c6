//! `pvi-codegen scaling`: the Panda family at several horizons, timed in
//! one harness binary, interleaved.

use pvi_codegen::command_line::ScalingArgs;
use pvi_codegen::harness::{self, Mode};
use std::process::{Command, ExitCode};
use std::time::Instant;

/// Runs `pvi-codegen scaling`.
pub(crate) fn scaling(args: ScalingArgs) -> Result<ExitCode, String> {
    let ScalingArgs {
        horizons,
        instances: count,
        ordering,
        code,
    } = args;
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
        crate::progress(&format!("scaling: N = {n}: compiling {name}"));
        let built = harness::build(&name, &generated.source, Mode::Timing)?;
        rows.push((n, name, spec, generated, gen_ms, built.build_seconds));
    }
    // one binary times every horizon, interleaved (`verify::timing::timing_main`)
    let modules: Vec<(&str, &str)> = rows
        .iter()
        .map(|(_, name, _, g, _, _)| (name.as_str(), g.source.as_str()))
        .collect();
    crate::progress("scaling: compiling the timing harness (every horizon in one binary)");
    let timing = harness::build_many("panda_scaling-timing", &modules, Mode::Timing)?;
    crate::progress(&format!(
        "scaling: timing {count} instances per horizon, interleaved"
    ));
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
