//! A throwaway crate that holds one generated solver and the verification
//! code, built in release mode, for `pvi-codegen verify` and
//! `pvi-codegen scaling`. All harness crates share one target directory
//! (`$PVI_HARNESS_DIR`, default `<temp>/pvi-codegen-harness`), so Clarabel
//! and the rest are compiled once and reused between runs.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Where harness crates and their shared target directory live.
pub fn harness_dir() -> PathBuf {
    std::env::var_os("PVI_HARNESS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("pvi-codegen-harness"))
}

/// What the harness binary runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `pvi_codegen::verify::harness_main`.
    Verify,
    /// `pvi_codegen::verify::timing::timing_main`, every module's solver at once.
    Timing,
    /// `pvi_codegen::verify::fuzz::fuzz_main`: hostile parameters.
    Fuzz,
}

/// A built harness: its binary and how long the build took.
pub struct Built {
    pub binary: PathBuf,
    pub build_seconds: f64,
}

/// Writes the crate for `module` (a generated source whose module is `name`)
/// and builds it with `cargo build --release`.
pub fn build(name: &str, source: &str, mode: Mode) -> Result<Built, String> {
    let suffix = match mode {
        Mode::Verify => "verify",
        Mode::Timing => "timing",
        Mode::Fuzz => "fuzz",
    };
    build_many(&format!("{name}-{suffix}"), &[(name, source)], mode)
}

/// One crate (directory `crate_dir` under [`harness_dir`]) holding several
/// generated modules `(name, source)`. Verifying with more than one, the
/// binary's first argument is the index of the module to run and the rest go
/// to the entry point; timing takes every module's solver, in order.
pub fn build_many(crate_dir: &str, modules: &[(&str, &str)], mode: Mode) -> Result<Built, String> {
    let root = harness_dir();
    let krate = root.join(crate_dir);
    std::fs::create_dir_all(krate.join("src")).map_err(|e| format!("{}: {e}", krate.display()))?;
    let codegen = Path::new(env!("CARGO_MANIFEST_DIR"));
    let package = format!("pvi-harness-{}", crate_dir.replace('_', "-"));
    let manifest = format!(
        "[package]\nname = \"{package}\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n[dependencies]\npvi-codegen = {{ path = {:?}, default-features = false, features = [\"verify\"] }}\n\n[workspace]\n",
        codegen.display().to_string()
    );
    let entry = match mode {
        Mode::Verify => "pvi_codegen::verify::harness_main(solver, &args).map(|verdict| match verdict { pvi_codegen::verify::Verdict::Passed => {} pvi_codegen::verify::Verdict::Disagreed => std::process::exit(1), pvi_codegen::verify::Verdict::Weak => std::process::exit(3) })",
        Mode::Timing => "pvi_codegen::verify::timing::timing_main(&mut solvers, &args)",
        Mode::Fuzz => "pvi_codegen::verify::fuzz::fuzz_main(solver, &args).map(|passed| if !passed { std::process::exit(1) })",
    };
    let mut main = format!("//! @generated harness for {} solver(s).\n", modules.len());
    let (mut arms, mut all) = (String::new(), String::new());
    for (i, (name, _)) in modules.iter().enumerate() {
        main.push_str(&format!(
            "mod solver_{i} {{\n    include!(\"solver_{i}.rs\");\n}}\npvi_codegen::adapt_solver!(Adapter{i}, solver_{i}::{name});\n"
        ));
        arms.push_str(&format!(
            "        {i} => &mut Adapter{i}::new() as &mut dyn pvi_codegen::verify::GeneratedSolver,\n"
        ));
        all.push_str(&format!("        Box::new(Adapter{i}::new()),\n"));
    }
    if mode == Mode::Timing {
        main.push_str(&format!(
            "\nfn main() {{\n    let args: Vec<String> = std::env::args().skip(1).collect();\n    let mut solvers: Vec<Box<dyn pvi_codegen::verify::GeneratedSolver>> = vec![\n{all}    ];\n    if let Err(e) = {entry} {{\n        eprintln!(\"error: {{e}}\");\n        std::process::exit(2);\n    }}\n}}\n"
        ));
    } else {
        let pick = if modules.len() > 1 {
            "args.remove(0).parse::<usize>().unwrap_or(usize::MAX)"
        } else {
            "0"
        };
        main.push_str(&format!(
            "\nfn main() {{\n    #[allow(unused_mut)] // only the multi-module harness removes the index\n    let mut args: Vec<String> = std::env::args().skip(1).collect();\n    if args.is_empty() && {multi} {{\n        eprintln!(\"error: harness: expected INDEX first\");\n        std::process::exit(2);\n    }}\n    let index = {pick};\n    let solver = match index {{\n{arms}        _ => {{\n            eprintln!(\"error: harness: no module {{index}}\");\n            std::process::exit(2);\n        }}\n    }};\n    if let Err(e) = {entry} {{\n        eprintln!(\"error: {{e}}\");\n        std::process::exit(2);\n    }}\n}}\n",
            multi = modules.len() > 1,
        ));
    }
    let write =
        |path: PathBuf, text: &str| crate::write_if_changed(&path, text).map_err(|e| e.to_string());
    write(krate.join("Cargo.toml"), &manifest)?;
    write(krate.join("src/main.rs"), &main)?;
    for (i, (_, source)) in modules.iter().enumerate() {
        write(krate.join(format!("src/solver_{i}.rs")), source)?;
    }
    let target = root.join("target");
    let start = Instant::now();
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["build", "--release", "--quiet", "--manifest-path"])
        .arg(krate.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .status()
        .map_err(|e| format!("running cargo: {e}"))?;
    if !status.success() {
        return Err(format!(
            "building the harness crate {} failed",
            krate.display()
        ));
    }
    Ok(Built {
        binary: target.join("release").join(&package),
        build_seconds: start.elapsed().as_secs_f64(),
    })
}
