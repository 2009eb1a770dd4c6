//! Spec fuzzing: arbitrary bytes and mutated valid specs go through
//! the parser, the checks and the generator: an error or a solver, never a
//! panic. And a property test over random valid specs: every one generates,
//! compiles (all in one release harness crate) and agrees with Clarabel.

use pvi_codegen::spec_fuzz::{
    extreme_valid_spec, mutate, mutate_with, random_bytes, random_valid_spec, run_one, Kind,
    Outcome,
};
use pvi_stats::Rng;
use std::process::Command;

/// Parse, check and (when valid) generate; true when a solver came out.
/// A panic anywhere fails the test with the input that caused it.
fn must_not_panic(text: &str) -> bool {
    match run_one(text) {
        Outcome::Generated | Outcome::Repeated => true,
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

/// Random specs at the edges of what the checks accept (weights from 1e-13
/// to 1e150, bounds up to 1e100 wide, every setting over its range): the
/// checks accept nearly all and each generates. The first campaign of
/// `fuzz-spec --kind random-spec` ran out of 24 GiB on a Schur order of 480
/// rows, now refused at its key.
#[test]
fn extreme_valid_specs_are_accepted_and_generate() {
    let mut rng = Rng::new(0xed6e);
    let mut accepted = 0;
    for k in 0..12 {
        let text = extreme_valid_spec(&mut rng, k);
        accepted += usize::from(must_not_panic(&text));
    }
    assert!(accepted >= 9, "only {accepted} of 12 accepted");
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
        let text = random_valid_spec(&mut rng, k, false);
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
