//! What the timing examples share: the count argument and the Panda spec.

/// The first argument as a positive count, `default` without one; a bad one
/// is a one-line error and exit code 2.
pub fn count_argument(name: &str, default: usize) -> usize {
    match std::env::args().nth(1).map(|a| a.parse()) {
        None => default,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("error: {name} must be a positive integer");
            std::process::exit(2);
        }
    }
}

/// The project's Panda spec, checked.
pub fn panda_problem() -> pvi_codegen::Problem {
    let path = format!(
        "{}/generated/specs/panda_pvi.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    pvi_codegen::load(&path).expect("valid spec")
}
