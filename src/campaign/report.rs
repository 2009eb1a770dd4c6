//! What a campaign found: one [`RunRecord`] per run (runs.csv) and their
//! totals (campaign.json), which [`CampaignReport::merge`] adds up across
//! shards.

use super::histogram::LogHistogram;
use crate::controller::Faults;
use crate::sim::{RunResult, Sample};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// A tick's time budget at 1 kHz for the controller (us): the rest of the
/// millisecond belongs to the robot's interface and the operating system.
pub const TICK_BUDGET_US: f64 = 100.0;

/// A sample inside D_s by more than this (m) is a violation.
pub const VIOLATION_ALLOWANCE: f64 = 1e-3;

/// Clearance standing for "no obstacle" (m): the identity of the minimum
/// that JSON can write (it has no infinity).
pub const NO_OBSTACLE: f64 = 1e9;

/// What the ticks of one run, or of many, add up to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickCounts {
    /// Control periods simulated.
    pub ticks: u64,
    /// Samples inside D_s by more than the allowance.
    pub violation_samples: u64,
    /// Ticks with a non-finite command.
    pub non_finite_outputs: u64,
    /// Ticks where the controller met a non-finite value (a measurement, its
    /// model or its own torque) and held a safe command instead. A campaign
    /// draws no non-finite reading, so each is the controller's own.
    #[serde(default)]
    pub non_finite_input_ticks: u64,
    /// Ticks whose QP gave no plan (neither the hard nor the soft one solved).
    pub non_solved_ticks: u64,
    /// Ticks planned by the soft-row QP (the hard one infeasible or stalled).
    pub soft_solved_ticks: u64,
    /// Ticks whose solve (or the hard one) hit the iteration bound.
    pub max_iterations_ticks: u64,
    /// Ticks without a usable operational-space model.
    pub model_fault_ticks: u64,
    /// Ticks whose operational-space model used J's damped inverse (near a
    /// singularity).
    #[serde(default)]
    pub damped_model_ticks: u64,
    /// Ticks over [`TICK_BUDGET_US`] in the best-of-runs timing.
    pub over_budget_ticks: u64,
    /// Largest commanded joint torque (N m).
    pub tau_max: f64,
    /// Largest |tau_i| / effort_i (at most 1 within the limits).
    pub effort_ratio_max: f64,
    /// Largest rate of the command libfranka receives (N m/s).
    pub tau_rate_max: f64,
    /// Ticks with a joint faster than its velocity limit (panda.toml), where
    /// libfranka would stop the robot.
    #[serde(default)]
    pub joint_velocity_limit_ticks: u64,
    /// Largest |qd_i| / velocity limit_i (at most 1 within the limits).
    #[serde(default)]
    pub joint_velocity_ratio_max: f64,
    /// Ticks with a joint outside its position range (panda.toml), where
    /// libfranka would stop the robot.
    #[serde(default)]
    pub joint_position_limit_ticks: u64,
    /// The largest distance of a joint outside its range (rad).
    #[serde(default)]
    pub joint_position_excess_max: f64,
    /// Ticks on which the joint-velocity guard acted (a joint beyond its
    /// onset; `crate::joint_guard`).
    #[serde(default)]
    pub velocity_guard_ticks: u64,
    /// Smallest distance to an obstacle's surface, D_s taken off (m).
    pub clearance_min: f64,
}

impl Default for TickCounts {
    fn default() -> Self {
        TickCounts {
            ticks: 0,
            violation_samples: 0,
            non_finite_outputs: 0,
            non_finite_input_ticks: 0,
            non_solved_ticks: 0,
            soft_solved_ticks: 0,
            max_iterations_ticks: 0,
            model_fault_ticks: 0,
            damped_model_ticks: 0,
            over_budget_ticks: 0,
            tau_max: 0.0,
            effort_ratio_max: 0.0,
            tau_rate_max: 0.0,
            joint_velocity_limit_ticks: 0,
            joint_velocity_ratio_max: 0.0,
            joint_position_limit_ticks: 0,
            joint_position_excess_max: 0.0,
            velocity_guard_ticks: 0,
            clearance_min: NO_OBSTACLE,
        }
    }
}

impl TickCounts {
    /// Counts one sample.
    fn count(&mut self, s: &Sample) {
        self.ticks += 1;
        self.violation_samples += u64::from(s.clearance < -VIOLATION_ALLOWANCE);
        self.non_finite_outputs += u64::from(!s.output_finite);
        self.non_finite_input_ticks += u64::from(s.faults.contains(Faults::NON_FINITE_INPUT));
        self.non_solved_ticks += u64::from(!matches!(s.status, "solved" | "soft_solved"));
        self.soft_solved_ticks += u64::from(s.status == "soft_solved");
        self.max_iterations_ticks += u64::from(s.stalled);
        self.model_fault_ticks += u64::from(s.faults.contains(Faults::MODEL));
        self.damped_model_ticks += u64::from(s.faults.contains(Faults::DAMPED_MODEL));
        self.over_budget_ticks += u64::from(s.tick_us_best > TICK_BUDGET_US);
        self.tau_max = self.tau_max.max(s.tau_max);
        self.effort_ratio_max = self.effort_ratio_max.max(s.effort_ratio);
        self.tau_rate_max = s.tau_rate.iter().fold(self.tau_rate_max, |m, v| m.max(*v));
        self.joint_velocity_limit_ticks += u64::from(s.joint_velocity_ratio > 1.0);
        self.joint_velocity_ratio_max = self.joint_velocity_ratio_max.max(s.joint_velocity_ratio);
        self.joint_position_limit_ticks += u64::from(s.joint_position_excess > 0.0);
        self.joint_position_excess_max =
            self.joint_position_excess_max.max(s.joint_position_excess);
        self.velocity_guard_ticks += u64::from(s.faults.contains(Faults::VELOCITY_GUARD));
        self.clearance_min = self.clearance_min.min(s.clearance);
    }

    /// Adds `other`'s counts (sums, and the extremes of both).
    pub fn add(&mut self, other: &TickCounts) {
        self.ticks += other.ticks;
        self.violation_samples += other.violation_samples;
        self.non_finite_outputs += other.non_finite_outputs;
        self.non_finite_input_ticks += other.non_finite_input_ticks;
        self.non_solved_ticks += other.non_solved_ticks;
        self.soft_solved_ticks += other.soft_solved_ticks;
        self.max_iterations_ticks += other.max_iterations_ticks;
        self.model_fault_ticks += other.model_fault_ticks;
        self.damped_model_ticks += other.damped_model_ticks;
        self.over_budget_ticks += other.over_budget_ticks;
        self.tau_max = self.tau_max.max(other.tau_max);
        self.effort_ratio_max = self.effort_ratio_max.max(other.effort_ratio_max);
        self.tau_rate_max = self.tau_rate_max.max(other.tau_rate_max);
        self.joint_velocity_limit_ticks += other.joint_velocity_limit_ticks;
        self.joint_velocity_ratio_max = self
            .joint_velocity_ratio_max
            .max(other.joint_velocity_ratio_max);
        self.joint_position_limit_ticks += other.joint_position_limit_ticks;
        self.joint_position_excess_max = self
            .joint_position_excess_max
            .max(other.joint_position_excess_max);
        self.velocity_guard_ticks += other.velocity_guard_ticks;
        self.clearance_min = self.clearance_min.min(other.clearance_min);
    }
}

/// One run of a campaign.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunRecord {
    /// The run's index in the campaign.
    pub index: u64,
    /// Obstacles in the scenario.
    pub obstacles: usize,
    /// What its ticks add up to.
    pub counts: TickCounts,
    /// The run could not be simulated: why.
    pub error: Option<String>,
    /// Its best-of-runs tick and solve times.
    pub times: Histograms,
}

impl RunRecord {
    /// The record of a simulated run.
    pub fn of(index: u64, obstacles: usize, r: &RunResult) -> RunRecord {
        let mut out = RunRecord {
            index,
            obstacles,
            ..RunRecord::default()
        };
        for s in &r.samples {
            out.counts.count(s);
            out.times.tick_us_best.add(s.tick_us_best);
            out.times.solve_us_best.add(s.solve_us_best);
        }
        out
    }

    /// What makes this run a failure (empty when it passed).
    pub fn failures(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(e) = &self.error {
            out.push(format!("not simulated: {e}"));
        }
        let c = &self.counts;
        let counts = [
            (c.violation_samples, "samples inside D_s - 1 mm"),
            (c.non_finite_outputs, "non-finite commands"),
            (
                c.non_finite_input_ticks,
                "ticks held for a non-finite value",
            ),
            (c.non_solved_ticks, "ticks without a plan"),
            (c.max_iterations_ticks, "ticks at the iteration bound"),
            (
                c.joint_velocity_limit_ticks,
                "ticks with a joint beyond its velocity limit",
            ),
            (
                c.joint_position_limit_ticks,
                "ticks with a joint outside its position range",
            ),
        ];
        for (n, what) in counts {
            if n > 0 {
                out.push(format!("{n} {what}"));
            }
        }
        if c.effort_ratio_max > 1.0 + 1e-9 {
            out.push(format!(
                "torque beyond an effort limit (ratio {:.3})",
                c.effort_ratio_max
            ));
        }
        out
    }

    /// The header of runs.csv.
    pub const CSV_HEADER: &'static str = "index,obstacles,ticks,clearance_min,violation_samples,non_finite_outputs,non_solved_ticks,soft_solved_ticks,max_iterations_ticks,model_fault_ticks,over_budget_ticks,tick_us_best_max,solve_us_best_max,tau_max,effort_ratio_max,tau_rate_max,damped_model_ticks,non_finite_input_ticks,joint_velocity_limit_ticks,joint_velocity_ratio_max,velocity_guard_ticks,joint_position_limit_ticks,joint_position_excess_max,error";

    /// The record as a line of runs.csv.
    pub fn csv_line(&self) -> String {
        let c = &self.counts;
        format!(
            "{},{},{},{:.6},{},{},{},{},{},{},{},{:.2},{:.2},{:.3},{:.4},{:.1},{},{},{},{:.4},{},{},{:.4},{}",
            self.index,
            self.obstacles,
            c.ticks,
            c.clearance_min,
            c.violation_samples,
            c.non_finite_outputs,
            c.non_solved_ticks,
            c.soft_solved_ticks,
            c.max_iterations_ticks,
            c.model_fault_ticks,
            c.over_budget_ticks,
            self.times.tick_us_best.max,
            self.times.solve_us_best.max,
            c.tau_max,
            c.effort_ratio_max,
            c.tau_rate_max,
            c.damped_model_ticks,
            c.non_finite_input_ticks,
            c.joint_velocity_limit_ticks,
            c.joint_velocity_ratio_max,
            c.velocity_guard_ticks,
            c.joint_position_limit_ticks,
            c.joint_position_excess_max,
            self.error
                .as_deref()
                .unwrap_or("")
                .replace([',', '\n'], ";")
        )
    }
}

/// Median, p99 and maximum of a histogram (us).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    /// The median.
    pub median: f64,
    /// The 99th percentile.
    pub p99: f64,
    /// The largest value.
    pub max: f64,
}

impl Percentiles {
    fn of(h: &LogHistogram) -> Percentiles {
        Percentiles {
            median: h.quantile(0.5),
            p99: h.quantile(0.99),
            max: h.max,
        }
    }
}

/// A failing run: where its scenario file is and what failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// The run's index.
    pub index: u64,
    /// Its scenario file, relative to the campaign's folder.
    pub scenario: String,
    /// What failed.
    pub reasons: Vec<String>,
}

/// campaign.json: the totals of the runs of one or more shards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignReport {
    /// The campaign's seed.
    pub seed: u64,
    /// Runs in the whole campaign (all shards).
    pub campaign_runs: u64,
    /// The shards whose runs are counted here, as "I/N".
    pub shards: Vec<String>,
    /// Runs counted here.
    pub runs: u64,
    /// Runs with any sample inside D_s - 1 mm.
    pub violations: u64,
    /// Runs that could not be simulated.
    pub errors: u64,
    /// What the ticks of all these runs add up to.
    #[serde(flatten)]
    pub counts: TickCounts,
    /// Best-of-runs tick time (us).
    pub tick_us_best: Percentiles,
    /// Best-of-runs solve time (us).
    pub solve_us_best: Percentiles,
    /// Controlled runs behind each best-of time.
    pub timing_runs: usize,
    /// The failing runs, by index.
    pub failures: Vec<Failure>,
    /// The time histograms behind the percentiles (for merging).
    pub histograms: Histograms,
}

/// The mergeable part of the timing.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Histograms {
    /// Best-of-runs tick times (us).
    pub tick_us_best: LogHistogram,
    /// Best-of-runs solve times (us).
    pub solve_us_best: LogHistogram,
}

impl Histograms {
    /// Adds every count of `other`.
    pub fn merge(&mut self, other: &Histograms) {
        self.tick_us_best.merge(&other.tick_us_best);
        self.solve_us_best.merge(&other.solve_us_best);
    }
}

/// Why shards cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// Nothing to merge.
    #[error("no campaign.json to merge")]
    Empty,
    /// Two shards of different campaigns.
    #[error("{shard}: campaign seed {seed} of {runs} runs, the first shard has seed {first_seed} of {first_runs} runs")]
    Mismatch {
        /// The shard that differs.
        shard: String,
        /// Its seed.
        seed: u64,
        /// Its campaign's run count.
        runs: u64,
        /// The first shard's seed.
        first_seed: u64,
        /// The first shard's run count.
        first_runs: u64,
    },
    /// The same shard twice.
    #[error("shard {0} appears twice")]
    Duplicate(String),
}

impl CampaignReport {
    /// The totals of `records`, shard `shard` of a campaign of `campaign_runs`.
    pub fn of(
        seed: u64,
        campaign_runs: u64,
        shard: String,
        timing_runs: usize,
        records: &[RunRecord],
        failures: Vec<Failure>,
    ) -> CampaignReport {
        let mut out = CampaignReport {
            seed,
            campaign_runs,
            shards: vec![shard],
            runs: 0,
            violations: 0,
            errors: 0,
            counts: TickCounts::default(),
            tick_us_best: Percentiles::default(),
            solve_us_best: Percentiles::default(),
            timing_runs,
            failures,
            histograms: Histograms::default(),
        };
        for r in records {
            out.runs += 1;
            out.violations += u64::from(r.counts.violation_samples > 0);
            out.errors += u64::from(r.error.is_some());
            out.counts.add(&r.counts);
            out.histograms.merge(&r.times);
        }
        out.update_percentiles();
        out
    }

    fn update_percentiles(&mut self) {
        self.tick_us_best = Percentiles::of(&self.histograms.tick_us_best);
        self.solve_us_best = Percentiles::of(&self.histograms.solve_us_best);
    }

    /// The totals of several shards of one campaign.
    pub fn merge(parts: &[CampaignReport]) -> Result<CampaignReport, MergeError> {
        let (first, rest) = parts.split_first().ok_or(MergeError::Empty)?;
        let mut out = first.clone();
        let mut seen: BTreeSet<String> = first.shards.iter().cloned().collect();
        for p in rest {
            if (p.seed, p.campaign_runs) != (first.seed, first.campaign_runs) {
                return Err(MergeError::Mismatch {
                    shard: p.shards.join(" "),
                    seed: p.seed,
                    runs: p.campaign_runs,
                    first_seed: first.seed,
                    first_runs: first.campaign_runs,
                });
            }
            for s in &p.shards {
                if !seen.insert(s.clone()) {
                    return Err(MergeError::Duplicate(s.clone()));
                }
            }
            out.shards.extend(p.shards.iter().cloned());
            out.runs += p.runs;
            out.violations += p.violations;
            out.errors += p.errors;
            out.counts.add(&p.counts);
            out.timing_runs = out.timing_runs.min(p.timing_runs);
            out.failures.extend(p.failures.iter().cloned());
            out.histograms.merge(&p.histograms);
        }
        out.failures.sort_by_key(|f| f.index);
        out.update_percentiles();
        Ok(out)
    }

    /// Every run of the campaign is counted here.
    pub fn complete(&self) -> bool {
        self.runs == self.campaign_runs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Pace, RunResult};

    fn sample(joint_velocity_ratio: f64, faults: Faults) -> Sample {
        Sample {
            joint_position_excess: 0.0,
            status: "solved",
            clearance: 0.1,
            output_finite: true,
            joint_velocity_ratio,
            faults,
            ..Sample::default()
        }
    }

    /// A tick with a joint over its velocity limit, and one held for a
    /// non-finite value, are counted, and each fails the run.
    #[test]
    fn velocity_limits_and_held_ticks_are_counted_and_fail_a_run() {
        let run = |samples: Vec<Sample>| {
            let r = RunResult {
                samples,
                non_solved: 0,
                soft_solved: 0,
                timing_runs: 1,
                pace: Pace::default(),
            };
            RunRecord::of(3, 1, &r)
        };
        let clean = run(vec![sample(0.99, Faults::default()); 4]);
        assert!(clean.failures().is_empty(), "{:?}", clean.failures());
        assert_eq!(clean.counts.joint_velocity_ratio_max, 0.99);
        let fast = run(vec![
            sample(0.5, Faults::default()),
            sample(1.2, Faults::default()),
            sample(2.5, Faults::default()),
        ]);
        assert_eq!(fast.counts.joint_velocity_limit_ticks, 2);
        assert_eq!(fast.counts.joint_velocity_ratio_max, 2.5);
        assert_eq!(
            fast.failures(),
            ["2 ticks with a joint beyond its velocity limit"]
        );
        let held = run(vec![
            sample(0.1, Faults::NON_FINITE_INPUT),
            sample(0.1, Faults::default()),
        ]);
        assert_eq!(held.counts.non_finite_input_ticks, 1);
        assert_eq!(held.failures(), ["1 ticks held for a non-finite value"]);
        let mut sum = fast.counts.clone();
        sum.add(&held.counts);
        assert_eq!(
            (sum.joint_velocity_limit_ticks, sum.non_finite_input_ticks),
            (2, 1)
        );
        assert_eq!(sum.joint_velocity_ratio_max, 2.5);
        // the guard acting is counted, and is no failure by itself
        let guarded = run(vec![
            sample(0.6, Faults::VELOCITY_GUARD),
            sample(0.7, Faults::VELOCITY_GUARD),
            sample(0.4, Faults::default()),
        ]);
        assert_eq!(guarded.counts.velocity_guard_ticks, 2);
        assert!(guarded.failures().is_empty(), "{:?}", guarded.failures());
        sum.add(&guarded.counts);
        assert_eq!(sum.velocity_guard_ticks, 2);
        let outside = run(vec![
            Sample {
                joint_position_excess: 0.02,
                ..sample(0.1, Faults::default())
            },
            sample(0.1, Faults::default()),
        ]);
        assert_eq!(outside.counts.joint_position_limit_ticks, 1);
        assert_eq!(outside.counts.joint_position_excess_max, 0.02);
        assert_eq!(
            outside.failures(),
            ["1 ticks with a joint outside its position range"]
        );
    }
}
