//! The generator's output, pinned by hash: every spec of `generated/specs`
//! (tests included), the tiny snapshot spec and the Panda family at
//! N = 5, 10, 40 and 80 must generate exactly the files whose SHA-256 is
//! stored in `tests/golden/hashes.txt`.
//!
//! A change that alters the output on purpose re-accepts the hashes with
//! `PVI_GOLDEN_OVERWRITE=1 cargo test -p pvi-codegen --test golden`, and says
//! so in its commit; a refactoring must leave them alone.

use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::Path;

/// (label, spec text) for every pinned spec.
fn pinned_specs() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    for folder in [
        "../generated/specs",
        "../generated/specs/tests",
        "tests/specs",
    ] {
        let mut found: Vec<_> = std::fs::read_dir(dir.join(folder))
            .expect("spec folder")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .filter(|p| folder != "tests/specs" || p.file_stem().is_some_and(|s| s == "tiny"))
            .collect();
        found.sort();
        paths.extend(found.into_iter().map(|p| (folder, p)));
    }
    let mut specs: Vec<(String, String)> = paths
        .into_iter()
        .map(|(folder, p)| {
            let label = format!("{folder}/{}", p.file_name().unwrap().to_string_lossy());
            (label, std::fs::read_to_string(&p).expect("readable spec"))
        })
        .collect();
    let panda =
        std::fs::read_to_string(dir.join("../generated/specs/panda_pvi.toml")).expect("panda spec");
    for n in [5, 10, 40, 80] {
        let text = panda.replace("horizon = 10\n", &format!("horizon = {n}\n"));
        assert_ne!(text, panda.replace("horizon = 10\n", "horizon = 0\n"));
        specs.push((format!("panda_pvi at N = {n}"), text));
    }
    specs
}

fn hashes() -> String {
    let mut out = String::new();
    for (label, text) in pinned_specs() {
        let problem = pvi_codegen::parse_spec(&text, &label).expect("valid spec");
        let source = pvi_codegen::generate(&problem).source;
        let digest = Sha256::digest(source.as_bytes());
        let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
        writeln!(out, "{hex} {:>8} {label}", source.len()).unwrap();
    }
    out
}

#[test]
fn generated_files_match_their_pinned_hashes() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/hashes.txt");
    let actual = hashes();
    if std::env::var_os("PVI_GOLDEN_OVERWRITE").is_some() {
        std::fs::write(&path, &actual).expect("writable");
        return;
    }
    let expected = std::fs::read_to_string(&path).expect("stored hashes");
    let changed: Vec<_> = actual
        .lines()
        .zip(expected.lines())
        .filter(|(a, e)| a != e)
        .map(|(a, e)| format!("  now    {a}\n  pinned {e}"))
        .collect();
    assert!(
        changed.is_empty() && actual.lines().count() == expected.lines().count(),
        "generated output changed ({} of {} files):\n{}\nreview, then accept with PVI_GOLDEN_OVERWRITE=1",
        changed.len(),
        expected.lines().count(),
        changed.join("\n")
    );
}
