//! The `pvi-codegen` command line's arguments (clap), in the library so
//! that the tests can check every command the docs print against them.
//! *Semver exempt*: the binary's interface is its `--help`, not this module.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Spec file in, Rust source for a specialised interior-point QP solver out.
#[derive(Parser, Debug)]
#[command(
    name = "pvi-codegen",
    version,
    about,
    after_help = "Exit codes: 0 success, 1 the job ran and failed (a spec refused; verify: a disagreement or a weak run), 2 usage error, 3 the tool could not run (verify's harness)."
)]
pub struct Cli {
    /// What to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Write the generated module for SPEC to FILE (`-o -`: standard output), or its C API crate to DIR.
    Generate {
        /// The spec file (TOML).
        spec: PathBuf,
        /// Where to write the module; `-` for standard output.
        #[arg(short, long, value_name = "FILE", required_unless_present = "c_api")]
        output: Option<PathBuf>,
        /// Also write a crate with the solver's C API into DIR (staticlib and
        /// cdylib, no_std, `include/<name>.h`).
        #[arg(long, value_name = "DIR")]
        c_api: Option<PathBuf>,
    },
    /// Print what the generator would build for SPEC, and why.
    Check {
        /// The spec file (TOML).
        spec: PathBuf,
    },
    /// Build SPEC's solver and check it against Clarabel on seeded instances.
    Verify(VerifyArgs),
    /// Time the Panda family at several horizons (generation, compile, solve).
    Scaling(ScalingArgs),
    /// Random bytes and mutated specs through parse, check and generate: no panic allowed.
    FuzzSpec(FuzzSpecArgs),
    /// Hostile parameter sets through SPEC's generated solver: no panic, no NaN in a Solved solution.
    Fuzz(FuzzArgs),
}

/// `pvi-codegen fuzz`'s arguments.
#[derive(clap::Args, Debug)]
pub struct FuzzArgs {
    /// The spec file (TOML) whose solver is fuzzed.
    pub spec: String,
    /// Hostile parameter sets to solve.
    #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub cases: u64,
    /// The random stream's seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// `pvi-codegen fuzz-spec`'s arguments.
#[derive(clap::Args, Debug)]
pub struct FuzzSpecArgs {
    /// Specs to mutate (default: three built-in seeds with rows, bounds, soft rows and per-stage data).
    pub specs: Vec<PathBuf>,
    /// Inputs to run: half random bytes, half mutated specs (all of one kind with --kind).
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub cases: u64,
    /// The random stream's seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Only inputs of this kind: random bytes, one kind of mutation, or random valid specs.
    #[arg(long, value_enum)]
    pub kind: Option<crate::spec_fuzz::Kind>,
}

/// `pvi-codegen verify`'s arguments.
#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    /// The spec file (TOML).
    pub spec: String,
    /// Seeded instances to solve.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..))]
    pub instances: u64,
    /// The first instance's seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A JSON list of parameter sets in the layout of `Params`, instead of seeded instances.
    #[arg(long, value_name = "FILE")]
    pub params: Option<String>,
    /// Also write the report to REPORT.
    #[arg(long, value_name = "REPORT")]
    pub out: Option<String>,
    /// Accept a run whose instances exercised no row or bound the spec has.
    #[arg(long)]
    pub allow_weak: bool,
    /// Test only: perturb one emitted constant (`Q[0][0]` by 1 %).
    #[arg(long, hide = true)]
    pub perturb_constant: bool,
    /// Test only: plant a fault in the emitted solver.
    #[arg(long, hide = true, value_parser = ["kernel-sign", "multiplier-scale", "dropped-refinement"])]
    pub mutate: Option<String>,
}

/// `pvi-codegen scaling`'s arguments: the Panda QP family at several
/// horizons, with generation time, generated lines, compile time and solve
/// time as a table.
#[derive(clap::Args, Debug)]
pub struct ScalingArgs {
    /// The horizons, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "5,10,20,40")]
    pub horizons: Vec<usize>,
    /// Instances timed at each horizon.
    #[arg(long, default_value_t = 900, value_parser = clap::value_parser!(u64).range(1..))]
    pub instances: u64,
    /// The elimination order.
    #[arg(long, default_value = "auto", value_parser = ["auto", "min_degree", "stagewise", "schur", "range_space"])]
    pub ordering: String,
    /// The code mode.
    #[arg(long, default_value = "auto", value_parser = ["auto", "unrolled", "looped"])]
    pub code: String,
}
