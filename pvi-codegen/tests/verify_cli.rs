//! `pvi-codegen verify`: a correct solver passes, a deliberately broken one
//! (one emitted constant perturbed) is caught with the first disagreeing
//! instance named, and a malformed params file names entry and field.
//! Builds a release harness crate (cached under the target directory).

use std::process::Command;

fn verify(args: &[&str]) -> (bool, String, String) {
    let (code, stdout, stderr) = verify_code(args);
    (code == 0, stdout, stderr)
}

/// The exit code and the outputs of `pvi-codegen verify ARGS`.
fn verify_code(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pvi-codegen"))
        .arg("verify")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env(
            "PVI_HARNESS_DIR",
            concat!(env!("CARGO_TARGET_TMPDIR"), "/pvi-harness"),
        )
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn verify_passes_catches_a_perturbed_constant_and_rejects_bad_params() {
    let (ok, report, err) = verify(&["tests/specs/tiny.toml", "--instances", "200"]);
    assert!(ok, "{report}\n{err}");
    assert!(report.contains("instances agreed: 200 / 200"), "{report}");
    assert!(report.contains("median time per instance"), "{report}");
    // standard error is a pipe here, not a terminal: no progress lines
    assert!(!err.contains("building the generated solver"), "{err}");
    assert!(!err.contains(" / 200 instances"), "{err}");

    let (ok, report, _) = verify(&[
        "tests/specs/tiny.toml",
        "--instances",
        "200",
        "--perturb-constant",
    ]);
    assert!(!ok, "a perturbed solver must fail:\n{report}");
    assert!(report.contains("first disagreeing instance: "), "{report}");

    let (ok, _, err) = verify(&[
        "../generated/specs/panda_pvi.toml",
        "--params",
        "tests/specs/bad_params.json",
    ]);
    assert!(!ok);
    assert!(
        err.contains("entry 1: field `phi`: expected 6 rows of 6 numbers, found 5 rows"),
        "{err}"
    );

    let (ok, report, _) = verify(&[
        "../generated/specs/panda_pvi.toml",
        "--params",
        "examples/panda_pvi_params.json",
    ]);
    assert!(ok, "{report}");
    assert!(report.contains("instances agreed: 2 / 2"), "{report}");
}

/// The coverage line of a verify run, parsed: (rows active %, infeasible %, iterations max).
fn coverage(report: &str) -> (f64, f64, u32) {
    let line = report
        .lines()
        .find(|l| l.starts_with("coverage: rows active in "))
        .unwrap_or_else(|| panic!("no coverage line:\n{report}"));
    let number_after = |key: &str| -> f64 {
        let rest = &line[line
            .find(key)
            .unwrap_or_else(|| panic!("`{key}` in {line}"))
            + key.len()..];
        rest.trim_start()
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .next()
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("a number after `{key}` in {line}"))
    };
    (
        number_after("rows active in"),
        number_after("infeasible"),
        number_after("iterations max") as u32,
    )
}

/// Issue 26's two shapes, which the generator once left unexercised: a
/// long time-varying family with per-stage rows and tight input bounds, and
/// the 12-state, 6-input one. Their instances activate rows and bounds,
/// stay mostly feasible, take iterations, and all agree with Clarabel.
#[test]
fn verify_exercises_long_varying_and_six_dof_families() {
    for spec in ["tests/specs/long_varying.toml", "tests/specs/six_dof.toml"] {
        let (ok, report, err) = verify(&[spec, "--instances", "200"]);
        assert!(ok, "{spec}:\n{report}\n{err}");
        assert!(report.contains("instances agreed: 200 / 200"), "{report}");
        let (rows, infeasible, iterations) = coverage(&report);
        assert!(rows >= 40.0, "{spec}: rows active in {rows} %:\n{report}");
        assert!(
            infeasible <= 20.0,
            "{spec}: {infeasible} % infeasible:\n{report}"
        );
        assert!(iterations > 0, "{spec}: no iteration taken:\n{report}");
        assert!(!report.contains("warning: weak run"), "{report}");
    }
}

/// Instances that activate nothing (a user's parameter sets at rest, far
/// inside every row and bound) make a weak run: it says so and fails,
/// unless --allow-weak.
#[test]
fn a_weak_run_is_reported_and_fails_unless_allowed() {
    let args = [
        "tests/specs/tiny.toml",
        "--params",
        "tests/specs/tiny_inactive.json",
    ];
    let (ok, report, err) = verify(&args);
    assert!(!ok, "a weak run must fail:\n{report}\n{err}");
    assert!(report.contains("instances agreed: 2 / 2"), "{report}");
    assert!(
        report
            .contains("warning: weak run: no feasible instance exercised state rows, input bounds"),
        "{report}"
    );
    assert!(err.contains("did not exercise"), "{err}");
    let mut allowed = args.to_vec();
    allowed.push("--allow-weak");
    let (ok, report, err) = verify(&allowed);
    assert!(ok, "--allow-weak accepts it:\n{report}\n{err}");
}

/// Tests of the tests: a generator with a planted fault (a sign flipped in
/// the KKT product kernel, the multipliers scaled the wrong way, every
/// refinement correction dropped) must fail verify, with the first
/// disagreeing instance named, on a spec where the same generator without
/// the fault passes. Dropped refinement shows where the static
/// regularisation is large (tests/specs/regularised.toml, 1e-6): at the
/// project specs' 1e-14 their solves meet the bars without refinement.
#[test]
fn verify_catches_a_deliberately_broken_generator() {
    let (ok, report, err) = verify(&["tests/specs/regularised.toml", "--instances", "200"]);
    assert!(
        ok,
        "the regularised spec passes without the fault:\n{report}\n{err}"
    );
    for (spec, mutation) in [
        ("../generated/specs/panda_pvi.toml", "kernel-sign"),
        ("../generated/specs/panda_pvi.toml", "multiplier-scale"),
        ("tests/specs/regularised.toml", "dropped-refinement"),
    ] {
        let (code, report, err) = verify_code(&[spec, "--instances", "200", "--mutate", mutation]);
        // exit 1: the job ran and the solver disagrees
        assert_eq!(
            code, 1,
            "{mutation} must be caught on {spec}:\n{report}\n{err}"
        );
        assert!(
            report.contains("first disagreeing instance: "),
            "{mutation}: {report}"
        );
        println!("{mutation}: {}", report.lines().next().unwrap_or(""));
    }
}
