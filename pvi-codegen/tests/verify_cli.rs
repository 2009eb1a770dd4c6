//! `pvi-codegen verify`: a correct solver passes, a deliberately broken one
//! (one emitted constant perturbed) is caught with the first disagreeing
//! instance named, and a malformed params file names entry and field.
//! Builds a release harness crate (cached under the target directory).

use std::process::Command;

fn verify(args: &[&str]) -> (bool, String, String) {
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
        out.status.success(),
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
