//! `pvi campaign --runs K --seed S --out DIR [--shard I/N] [--threads T]`
//! and `pvi campaign merge --out DIR SHARD_DIR...` (src/campaign).

use super::progress::Progress;
use crate::campaign::{self, CampaignReport, Config, Shard};
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// `pvi campaign`: run a campaign (or a shard of one), or merge shards.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CampaignArgs {
    /// `merge`: add up the shards' outputs.
    #[command(subcommand)]
    pub merge: Option<MergeCommand>,
    /// Randomized runs in the whole campaign.
    #[arg(long, value_name = "K", required = true, value_parser = clap::value_parser!(u64).range(1..))]
    pub runs: Option<u64>,
    /// The campaign's seed (run i is the same scenario for the same seed, in any shard).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Where campaign.json, runs.csv and failures/ go.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    /// Run only the I-th of N disjoint parts (0 <= I < N): the runs whose index is I modulo N.
    #[arg(long, value_name = "I/N", default_value = "0/1")]
    pub shard: Shard,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Time each run R times and keep each tick's best (the motion is the same each time).
    #[arg(long, value_name = "R", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=20))]
    pub timing_runs: u64,
}

/// The subcommand of `pvi campaign`.
#[derive(Subcommand, Debug)]
pub enum MergeCommand {
    /// Merge the campaign.json, runs.csv and failures/ of shard folders into one.
    Merge {
        /// Where the merged campaign goes.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// The shards' folders.
        #[arg(required = true, value_name = "SHARD_DIR")]
        shards: Vec<PathBuf>,
    },
}

/// One paragraph on what a campaign found.
pub fn summary(r: &CampaignReport) -> String {
    let c = &r.counts;
    let status = if r.complete() {
        String::new()
    } else {
        format!(
            " (shards {} of a {}-run campaign)",
            r.shards.join(" "),
            r.campaign_runs
        )
    };
    format!(
        "campaign seed {}: {} runs{status}, {} ticks; violations {}, non-finite outputs {}, ticks held for a non-finite value {}, ticks without a plan {}, soft-solved {}, at the iteration bound {}, model faults {}, damped model {}, errors {}; tick_us best-of-{} median {:.1} p99 {:.1} max {:.1} ({} over 100 us); solve_us median {:.1} p99 {:.1} max {:.1}; tau_max {:.1} N m (effort ratio {:.3}), tau_rate_max {:.0} N m/s, joint velocity at most {:.2} of its limit ({} ticks above, {} guarded), {} ticks outside a joint's range (at most {:.3} rad), clearance_min {:.4} m; {} failing runs",
        r.seed, r.runs, c.ticks, r.violations, c.non_finite_outputs, c.non_finite_input_ticks, c.non_solved_ticks, c.soft_solved_ticks,
        c.max_iterations_ticks, c.model_fault_ticks, c.damped_model_ticks, r.errors, r.timing_runs, r.tick_us_best.median,
        r.tick_us_best.p99, r.tick_us_best.max, c.over_budget_ticks, r.solve_us_best.median,
        r.solve_us_best.p99, r.solve_us_best.max, c.tau_max, c.effort_ratio_max, c.tau_rate_max, c.joint_velocity_ratio_max, c.joint_velocity_limit_ticks, c.velocity_guard_ticks, c.joint_position_limit_ticks, c.joint_position_excess_max,
        c.clearance_min, r.failures.len()
    )
}

/// Runs `pvi campaign`: the summary for standard output; Err (exit 1) when a run failed.
pub fn run(args: CampaignArgs) -> Result<String, String> {
    if let Some(MergeCommand::Merge { out, shards }) = args.merge {
        let parts: Vec<&std::path::Path> = shards.iter().map(PathBuf::as_path).collect();
        let report = campaign::merge(&parts, &out).map_err(|e| e.to_string())?;
        return finish(&report, &out);
    }
    let (Some(runs), Some(out)) = (args.runs, args.out) else {
        // clap requires both without `merge`
        return Err("pvi campaign needs --runs K and --out DIR".into());
    };
    let config = Config {
        runs,
        seed: args.seed,
        shard: args.shard,
        threads: args.threads.map(|t| t as usize),
        timing_runs: args.timing_runs as usize,
    };
    let progress = Progress::new("campaign", "runs", args.shard.indices(runs).count() as u64);
    let report = campaign::run(&config, &out, &|| progress.inc()).map_err(|e| e.to_string())?;
    progress.finish();
    finish(&report, &out)
}

/// The summary when every run passed; else the summary on standard
/// error and one line naming the failing runs (exit 1).
fn finish(report: &CampaignReport, out: &std::path::Path) -> Result<String, String> {
    let text = summary(report);
    if report.failures.is_empty() {
        return Ok(format!(
            "{text}\nwrote {}/campaign.json and runs.csv",
            out.display()
        ));
    }
    eprintln!("{text}");
    // the first few by name: the rest are in campaign.json
    let shown: Vec<&str> = report
        .failures
        .iter()
        .take(5)
        .map(|f| f.scenario.as_str())
        .collect();
    let more = report.failures.len() - shown.len();
    Err(format!(
        "{} of {} runs failed (each reproducible with `pvi simulate {}/<file>`): {}{}",
        report.failures.len(),
        report.runs,
        out.display(),
        shown.join(", "),
        if more > 0 {
            format!(" and {more} more, listed in campaign.json")
        } else {
            String::new()
        }
    ))
}
