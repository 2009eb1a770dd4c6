//! Spec fuzzing: arbitrary bytes and mutated valid specs go through
//! the parser, the checks and the generator: an error or a solver, never a
//! panic. And a property test over random valid specs: every one generates,
//! compiles (all in one release harness crate) and agrees with Clarabel.

use pvi_codegen::spec_fuzz::{mutate, mutate_with, random_bytes, run_one, Kind, Outcome};
use pvi_stats::Rng;
use std::process::Command;

/// Parse, check and (when valid) generate; true when a solver came out.
/// A panic anywhere fails the test with the input that caused it.
fn must_not_panic(text: &str) -> bool {
    match run_one(text) {
        Outcome::Generated => true,
        Outcome::Refused => false,
        Outcome::Panicked => panic!("the spec pipeline panicked on:\n{text}"),
    }
}

const SEEDS: [&str; 4] = [
    include_str!("specs/tiny.toml"),
    include_str!("../../generated/specs/panda_pvi.toml"),
    include_str!("../../generated/specs/tests/per_stage_bounded.toml"),
    include_str!("../../generated/specs/tests/soft_rows.toml"),
];

#[test]
fn arbitrary_bytes_and_mutated_specs_never_panic() {
    let mut rng = Rng::new(0x5bec);
    let mut generated = 0;
    let cases_bytes = 2000;
    for _ in 0..cases_bytes {
        must_not_panic(&random_bytes(&mut rng));
    }
    let cases_mutated = 1500;
    for k in 0..cases_mutated {
        let text = mutate(SEEDS[k % SEEDS.len()], &mut rng);
        if must_not_panic(&text) {
            generated += 1;
        }
    }
    println!(
        "{cases_bytes} byte strings and {cases_mutated} mutated specs: no panic; {generated} mutants were valid and generated"
    );
    // Some mutations keep the spec valid (a swapped line, a duplicate of an
    // equal value...): those must generate, and do.
    assert!(generated > 50, "only {generated} valid mutants");
}

/// Each kind alone on a seed with non-ASCII text: a cut inside a
/// multi-byte character panicked in the mutator itself (the fuzzer, not
/// the pipeline), which `pvi-codegen fuzz-spec` then ended on with exit 101.
#[test]
fn every_mutation_kind_runs_alone_on_non_ascii_text() {
    let seed = format!(
        "# é, ü and 漢字 in a comment\n{}name_note = \"é\"\n",
        SEEDS[0]
    );
    let mut rng = Rng::new(0xc0de);
    for kind in Kind::MUTATIONS {
        let mut changed = 0;
        for _ in 0..300 {
            let text = mutate_with(&seed, &mut rng, &[kind]);
            changed += usize::from(text != seed.trim_end());
            must_not_panic(&text);
        }
        assert!(changed > 0, "{kind:?} never changed the seed");
    }
}

fn random_matrix_spd(rng: &mut Rng, n: usize) -> String {
    if rng.chance(0.5) {
        let diag: Vec<String> = (0..n)
            .map(|_| format!("{}", 0.1 + rng.below(100) as f64 / 10.0))
            .collect();
        return format!("[{}]", diag.join(", "));
    }
    // L L' + I with small integer-tenths entries: symmetric positive definite.
    let l: Vec<Vec<f64>> = (0..n)
        .map(|r| {
            (0..n)
                .map(|c| {
                    if c <= r {
                        rng.below(20) as f64 / 10.0 - 1.0
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let rows: Vec<String> = (0..n)
        .map(|r| {
            let row: Vec<String> = (0..n)
                .map(|c| {
                    let v: f64 = (0..n).map(|k| l[r][k] * l[c][k]).sum::<f64>()
                        + if r == c { 1.0 } else { 0.0 };
                    format!("{v:?}")
                })
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

fn random_valid_spec(rng: &mut Rng, k: usize) -> String {
    let (n, nx, nu, nc) = (
        1 + rng.below(5),
        1 + rng.below(4),
        1 + rng.below(3),
        rng.below(4),
    );
    let mut s =
        format!("name = \"fuzz_{k}\"\nhorizon = {n}\nstates = {nx}\ninputs = {nu}\n\n[cost]\n");
    s += &format!(
        "state = {}\ninput = {}\n",
        random_matrix_spd(rng, nx),
        random_matrix_spd(rng, nu)
    );
    if rng.chance(0.3) {
        s += &format!("terminal = {}\n", random_matrix_spd(rng, nx));
    }
    s += &format!(
        "\n[dynamics]\ntime_varying = {}\naffine = {}\n\n[constraints]\nstate_rows = {nc}\n",
        rng.chance(0.3),
        rng.chance(0.3)
    );
    if nc > 0 && rng.chance(0.4) {
        s += "state_matrix = \"per_stage\"\n";
    }
    if rng.chance(0.5) {
        let lo: Vec<String> = (0..nu)
            .map(|_| format!("-{}", 10 + rng.below(40)))
            .collect();
        let hi: Vec<String> = (0..nu).map(|_| format!("{}", 10 + rng.below(40))).collect();
        s += &format!(
            "input_lower = [{}]\ninput_upper = [{}]\n",
            lo.join(", "),
            hi.join(", ")
        );
    }
    if nc > 0 && rng.chance(0.3) {
        s += &format!(
            "soft_penalty = {}\nsoft_quadratic = {}\n",
            100 * (1 + rng.below(100)),
            1 + rng.below(10)
        );
    }
    let ordering = rng.pick(&["auto", "min_degree", "stagewise", "schur", "range_space"]);
    let code = rng.pick(&["auto", "unrolled", "looped"]);
    s += &format!("\n[solver]\nmax_iterations = 60\ntolerance = 1e-9\nordering = \"{ordering}\"\ncode = \"{code}\"\n");
    s
}

#[test]
fn random_valid_specs_generate_compile_and_agree_with_clarabel() {
    const SPECS: usize = 8;
    const INSTANCES: &str = "30";
    let mut rng = Rng::new(0xface);
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("spec-fuzz");
    std::fs::create_dir_all(&dir).unwrap();
    let mut modules = Vec::new();
    let mut paths = Vec::new();
    let mut modes = Vec::new();
    for k in 0..SPECS {
        let text = random_valid_spec(&mut rng, k);
        let problem = pvi_codegen::parse_spec(&text, "random.toml")
            .unwrap_or_else(|e| panic!("a random valid spec was refused: {e}\n{text}"));
        let path = dir.join(format!("fuzz_{k}.toml"));
        std::fs::write(&path, &text).unwrap();
        paths.push(path);
        let generated = pvi_codegen::generate(&problem);
        modes.push(format!(
            "{}, {}",
            generated.summary.strategy, generated.summary.code
        ));
        modules.push((problem.name.clone(), generated.source));
    }
    std::env::set_var(
        "PVI_HARNESS_DIR",
        concat!(env!("CARGO_TARGET_TMPDIR"), "/pvi-harness"),
    );
    let refs: Vec<(&str, &str)> = modules
        .iter()
        .map(|(n, s)| (n.as_str(), s.as_str()))
        .collect();
    let built =
        pvi_codegen::harness::build_many("spec-fuzz", &refs, pvi_codegen::harness::Mode::Verify)
            .expect("every generated solver compiles");
    println!(
        "{SPECS} random specs compiled in {:.0} s",
        built.build_seconds
    );
    for (k, path) in paths.iter().enumerate() {
        let out = Command::new(&built.binary)
            .arg(k.to_string())
            .arg(path)
            .args([INSTANCES, "17"])
            .output()
            .expect("harness runs");
        let report = String::from_utf8_lossy(&out.stdout);
        let spec = std::fs::read_to_string(path).unwrap();
        println!(
            "fuzz_{k} ({}): {}",
            modes[k],
            report.lines().next().unwrap_or("")
        );
        // The family's bars (objective 1e-7, solution 1e-5, multipliers 1e-4,
        // 1e-2 with soft rows): every instance within them.
        let agreed: usize = report
            .split("instances agreed: ")
            .nth(1)
            .and_then(|s| s.split(" /").next())
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(0);
        let total: usize = INSTANCES.parse().unwrap();
        assert!(
            agreed == total,
            "fuzz_{k}: {agreed} / {total} agree\n{report}\n{}\n{spec}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
