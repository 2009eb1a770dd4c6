//! `pvi-franka`: the PVI controller on a real Panda (`run`, with
//! `--features robot`), or a recorded state log through the same 1 kHz
//! callback without a robot (`dry-run`). Step by step: docs/franka.md.

use clap::{Parser, Subcommand};
use pvi::qp::PandaPviRateSafeQp;
use pvi::sim::run::panda_controller;
use pvi::sim::Scenario;
use pvi_franka::replay;
#[cfg(feature = "robot")]
use pvi_franka::robot;
use std::io::Write as _;
use std::process::ExitCode;

/// The PVI controller on a Franka Emika Panda.
#[derive(Parser)]
#[command(name = "pvi-franka", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Replay a state log (the log.csv of `pvi simulate`) through the torque callback.
    DryRun {
        /// The scenario the log was recorded with (a built-in name or a file).
        scenario: String,
        /// The log.csv.
        log: String,
        /// Passes over the log; each period's time is the best of them.
        #[arg(long, default_value_t = 3)]
        passes: usize,
    },
    /// Run the scenario's controller on the arm at ADDRESS (needs `--features robot`).
    Run {
        /// The robot's address (its FCI IP).
        address: String,
        /// The scenario: reference, obstacles, gains (a built-in name or a file).
        scenario: String,
        /// Turn libfranka's rate limiter off (the controller keeps the rate itself).
        #[arg(long)]
        no_limit_rate: bool,
        /// -1 if libfranka's O_F_ext_hat_K points the other way on your arm (docs/franka.md).
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        force_sign: f64,
    },
}

fn scenario(name: &str) -> Result<Scenario, String> {
    Scenario::load(name).map_err(|e| e.to_string())
}

fn controller(s: &Scenario) -> Result<pvi::robot::PandaController<PandaPviRateSafeQp>, String> {
    panda_controller::<PandaPviRateSafeQp>(s, true)
        .map(|(c, _)| c)
        .map_err(|e| e.to_string())
}

fn dry_run(scenario_name: &str, log: &str, passes: usize) -> Result<(), String> {
    let s = scenario(scenario_name)?;
    let locked = controller(&s)?.model.locked_angle;
    let text = std::fs::read_to_string(log).map_err(|e| format!("{log}: {e}"))?;
    let recorded = replay::read_log(log, &text, locked).map_err(|e| e.to_string())?;
    let controllers = (0..passes.max(1))
        .map(|_| controller(&s))
        .collect::<Result<Vec<_>, _>>()?;
    let report = replay::dry_run(&recorded, controllers);
    let t = &report.callback_us;
    // a closed standard output (`| head`) is no error
    let _ = writeln!(
        std::io::stdout(),
        "dry run of {} ({} periods, best of {passes} passes): callback us median {:.1} p99 {:.1} max {:.1}; \
         replayed commands within {:.2e} N m of the log's; command rate max {:.0} N m/s ({} periods over 1000); stops {}",
        s.id, report.ticks, t.median, t.p99, t.max, report.largest_difference, report.rate_max, report.over_rate, report.stops
    );
    Ok(())
}

#[cfg(feature = "robot")]
fn run(
    address: &str,
    scenario_name: &str,
    limit_rate: bool,
    force_sign: f64,
) -> Result<(), String> {
    let s = scenario(scenario_name)?;
    robot::run(address, controller(&s)?, s.duration, limit_rate, force_sign)
}

#[cfg(not(feature = "robot"))]
fn run(_: &str, _: &str, _: bool, _: f64) -> Result<(), String> {
    Err(
        "built without the robot connection: cargo run -p pvi-franka --features robot -- run ..."
            .into(),
    )
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::DryRun {
            scenario,
            log,
            passes,
        } => dry_run(scenario, log, *passes),
        Command::Run {
            address,
            scenario,
            no_limit_rate,
            force_sign,
        } => run(address, scenario, !no_limit_rate, *force_sign),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
