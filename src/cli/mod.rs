//! The `pvi` command line (src/bin/pvi.rs is a thin wrapper).

pub mod panda;
pub mod simulate;

/// Usage, printed for `--help` and on a bad command.
pub const USAGE: &str = "usage: pvi simulate SCENARIO|--all [--out DIR] [--timing-runs K] [--pace free|sleep|spin] [--plant-inertials primary|alternative] [--plant-friction | --plant-stiction] | pvi panda --q q1,...,q7 [--qd ...] [--qdd ...] [--locked]";

/// Dispatches `args` (without the program name).
pub fn run(args: &[String]) -> Result<String, String> {
    match args.first().map(String::as_str) {
        Some("panda") => panda::run(&args[1..]),
        Some("simulate") => simulate::run_command(&args[1..]),
        Some("-h" | "--help") => Ok(USAGE.to_owned()),
        Some(other) => Err(format!("unknown command `{other}`; {USAGE}")),
        None => Err(USAGE.to_owned()),
    }
}
