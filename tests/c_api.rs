//! The C API (`pvi-codegen generate SPEC --c-api DIR`): the crate builds
//! as a no_std staticlib and cdylib, its header compiles as C99 and as C++,
//! the C driver examples/c/roundtrip.c built with the system's cc solves the
//! same seeded instances as the Rust module, to the bit, and neither library
//! pulls in a symbol of Rust's std. examples/c/panda_pvi_example.c runs.

use pvi_codegen::verify::{self, GeneratedSolver, Instance};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(cmd: &mut Command, what: &str) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Writes and builds the C API crate of `spec` (under generated/specs);
/// returns (problem, crate dir, staticlib).
fn build(spec: &str) -> (pvi_codegen::Problem, PathBuf, PathBuf) {
    let problem = pvi_codegen::load(root().join("generated/specs").join(spec)).unwrap();
    let dir = root().join("target/c-api").join(&problem.name);
    pvi_codegen::c_api::write_c_api(&problem, &dir).unwrap();
    run(
        Command::new(env!("CARGO"))
            .args(["build", "--release", "--quiet", "--manifest-path"])
            .arg(dir.join("Cargo.toml"))
            .env_remove("CARGO_TARGET_DIR"),
        "cargo build of the C API crate",
    );
    let lib = dir.join(format!("target/release/lib{}.a", problem.name));
    assert!(lib.exists(), "{}", lib.display());
    (problem, dir, lib)
}

/// The instance's parameters in the C struct's order (every field a double).
fn flatten(p: &pvi_codegen::Problem, inst: &Instance) -> Vec<f64> {
    let mut v = Vec::new();
    let mats = |ms: &[Vec<Vec<f64>>], v: &mut Vec<f64>| {
        for m in ms {
            v.extend(m.iter().flatten());
        }
    };
    mats(&inst.phi, &mut v);
    mats(&inst.gamma, &mut v);
    v.extend(inst.c.iter().flatten());
    v.extend(&inst.x0);
    v.extend(inst.x_ref.iter().flatten());
    v.extend(inst.u_ref.iter().flatten());
    if p.state_rows > 0 {
        mats(&inst.a, &mut v);
        v.extend(inst.b.iter().flatten());
    }
    v.extend(&inst.u_prev);
    v
}

fn check_header(dir: &Path, name: &str) {
    let header = dir.join(format!("include/{name}.h"));
    for (compiler, args) in [
        (
            "cc",
            vec![
                "-std=c99",
                "-pedantic",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-fsyntax-only",
                "-x",
                "c",
            ],
        ),
        (
            "c++",
            vec![
                "-std=c++11",
                "-pedantic",
                "-Wall",
                "-Werror",
                "-fsyntax-only",
                "-x",
                "c++",
            ],
        ),
    ] {
        run(
            Command::new(compiler).args(&args).arg(&header),
            &format!("{compiler} on {name}.h"),
        );
    }
}

/// No symbol of Rust's std in the library: the solver is no_std.
fn check_no_std(lib: &Path) {
    let symbols = run(Command::new("nm").arg("-C").arg(lib), "nm");
    let std_symbols: Vec<&str> = symbols.lines().filter(|l| l.contains(" std::")).collect();
    assert!(
        std_symbols.is_empty(),
        "std symbols: {:?}",
        &std_symbols[..std_symbols.len().min(5)]
    );
    assert!(
        symbols.contains(" T ") && symbols.contains("_solve"),
        "no exported solve"
    );
}

/// How the C driver solves: cold at the spec's settings, or with
/// `Settings` (max_iterations, tolerance) set and, with `warm`, every solve warm.
#[derive(Clone, Copy)]
struct Driving {
    settings: Option<(u32, f64)>,
    warm: bool,
}

const COLD: Driving = Driving {
    settings: None,
    warm: false,
};

fn roundtrip(spec: &str, solver: &mut dyn GeneratedSolver, instances: usize) {
    roundtrip_driven(spec, solver, instances, COLD)
}

/// The C driver against `solver` (its settings already those of `driving`).
fn roundtrip_driven(
    spec: &str,
    solver: &mut dyn GeneratedSolver,
    instances: usize,
    driving: Driving,
) {
    let (p, dir, lib) = build(spec);
    check_header(&dir, &p.name);
    check_no_std(&lib);
    let so = dir.join(format!("target/release/lib{}.so", p.name));
    check_no_std(&so);
    let exe = dir.join("roundtrip");
    run(
        Command::new("cc")
            .args(["-std=c11", "-O2", "-Wall", "-Werror"])
            .arg(format!("-DPVI_NAME={}", p.name))
            .arg(format!("-DPVI_HEADER=\"{}.h\"", p.name))
            .arg("-I")
            .arg(dir.join("include"))
            .arg(root().join("examples/c/roundtrip.c"))
            .arg(&lib)
            .arg("-lm")
            .arg("-o")
            .arg(&exe),
        "cc roundtrip.c",
    );
    let mut input = String::new();
    let mut cases = Vec::new();
    for i in 0..instances {
        let activity = verify::activity_for(&p, i);
        let inst = verify::random_instance(&p, 77_000 + i as u64, activity);
        for v in flatten(&p, &inst) {
            // NaN and infinities as C's scanf reads them
            input.push_str(&format!("{v:e} ").replace("inf", "INF"));
        }
        input.push('\n');
        cases.push(inst);
    }
    // through a file: a pipe both ways would fill up and stall both sides
    let input_file = dir.join("instances.txt");
    std::fs::write(&input_file, input).unwrap();
    let mut command = Command::new(&exe);
    if let Some((max_iterations, tolerance)) = driving.settings {
        command
            .arg(max_iterations.to_string())
            .arg(format!("{tolerance:e}"));
        if driving.warm {
            command.arg("warm");
        }
    }
    let out = command
        .stdin(Stdio::from(std::fs::File::open(&input_file).unwrap()))
        .output()
        .unwrap();
    assert!(out.status.success());
    let lines: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), instances);
    let (n, nx, nu) = (p.horizon, p.states, p.inputs);
    let (mut solved, mut invalid) = (0, 0);
    for (inst, line) in cases.iter().zip(&lines) {
        let v: Vec<f64> = line.split(' ').map(|t| t.parse().unwrap()).collect();
        let ours = if driving.warm {
            solver.solve_warm_timed(inst, 1).0
        } else {
            solver.solve_instance(inst)
        };
        let status = match ours.status.unwrap() {
            verify::Status::Solved => 0.0,
            verify::Status::MaxIterations => 1.0,
            verify::Status::Infeasible => 2.0,
            verify::Status::InvalidInput => 3.0,
            verify::Status::Other => -1.0,
        };
        assert_eq!(v[0], status, "{line}");
        assert_eq!(v[1], f64::from(ours.iterations));
        solved += usize::from(status == 0.0);
        invalid += usize::from(status == 3.0);
        if status == 3.0 {
            continue;
        }
        // the same code on the same data: the same bits
        assert_eq!(v[2].to_bits(), ours.objective.to_bits(), "objective");
        let u = ours.u.iter().flatten();
        let x = ours.x.iter().flatten();
        for (c, r) in v[3..3 + n * nu].iter().zip(u) {
            assert_eq!(c.to_bits(), r.to_bits(), "u");
        }
        for (c, r) in v[3 + n * nu..3 + n * (nu + nx)].iter().zip(x) {
            assert_eq!(c.to_bits(), r.to_bits(), "x");
        }
    }
    println!("{}: {instances} instances through C, {solved} solved, {invalid} invalid input, bit for bit as the Rust module", p.name);
    assert!(solved > instances / 2 && invalid > 0);
}

#[test]
fn panda_pvi_from_c_is_the_rust_solver_and_the_example_runs() {
    pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);
    roundtrip("panda_pvi.toml", &mut PandaPvi::new(), 300);
    // the settings and warm start through C: the same bits as in Rust
    let (max_iterations, tolerance) = (12, 1e-7);
    let mut warm = PandaPvi::new();
    let settings = pvi_generated::panda_pvi::Settings {
        max_iterations,
        tolerance,
    };
    warm.solver().set_settings(settings).unwrap();
    let driving = Driving {
        settings: Some((max_iterations, tolerance)),
        warm: true,
    };
    roundtrip_driven("panda_pvi.toml", &mut warm, 300, driving);
    let (_, dir, lib) = build("panda_pvi.toml");
    let exe = dir.join("example");
    run(
        Command::new("cc")
            .args(["-std=c11", "-O2", "-Wall", "-Werror", "-I"])
            .arg(dir.join("include"))
            .arg(root().join("examples/c/panda_pvi_example.c"))
            .arg(&lib)
            .arg("-o")
            .arg(&exe),
        "cc panda_pvi_example.c",
    );
    let out = run(&mut Command::new(&exe), "the example");
    println!("{out}");
    assert!(out.starts_with("solved in "), "{out}");
}

#[test]
fn rate_rows_from_c_are_the_rust_solver() {
    pvi_codegen::adapt_solver!(RateRows, pvi_generated::test_specs::rate_rows);
    roundtrip("tests/rate_rows.toml", &mut RateRows::new(), 300);
}

#[test]
fn time_varying_affine_from_c_is_the_rust_solver() {
    pvi_codegen::adapt_solver!(Varying, pvi_generated::test_specs::time_varying_affine);
    roundtrip("tests/time_varying_affine.toml", &mut Varying::new(), 300);
}

#[test]
fn soft_rows_from_c_are_the_rust_solver() {
    pvi_codegen::adapt_solver!(SoftRows, pvi_generated::test_specs::soft_rows);
    roundtrip("tests/soft_rows.toml", &mut SoftRows::new(), 300);
}
