//! Metrics of a run (pvi-math.md section 7), with the thresholds
//! they use written down:
//!
//! - `d_min`: smallest distance from the flange to an obstacle centre (m);
//! - `final_error`: distance of the final position from the final reference (m);
//! - `t_dur`: time during which |F_mod| > `T_DUR_THRESHOLD` (the commanded
//!   force deviates from the nominal impedance force) (s);
//! - `deviation_s`: time during which |p - p_nominal| > `DEVIATION_THRESHOLD` (s),
//!   and `deviation_start_s`, the first time it is (the paper's second
//!   fingerprint of a controller: 1.4 s for its 1-step one in guidance);
//! - `mae_position`: mean |p - p_nominal| against the nominal, unperturbed
//!   run (m), over the whole run with |.| the Euclidean norm; eq. (75)
//!   averages over t in [0, `MAE_WINDOW`] s, and its |.| may be the sum
//!   over the axes, so `mae_position_window`, `mae_position_axis_sum` and
//!   `mae_position_window_axis_sum` give the other three readings;
//! - `stall_s`: time the arm moves slower than `STALL_SPEED` within
//!   `STALL_CLEARANCE` of a safety sphere (the paper's 1-step robot kept
//!   "a velocity close to zero in all its components", Fig. 7);
//! - `min_h`, `violations` (samples closer than D_s - 1 mm), timing statistics,
//!   and the same over the best of `timing_runs` identical runs,
//!   `iterations_max`, `non_solved`, `soft_solved`, `faults` (ticks with any
//!   fault) and `fault_ticks` per kind, `tau_max` (largest commanded joint
//!   torque, N m), `tau_rate_max` (largest change of a commanded joint
//!   torque between ticks over the control period, N m/s, overall and per
//!   joint: Franka's interface limits it to 1000 N m/s) and
//!   `non_finite_outputs`.

use super::run::{RunResult, Sample};
use crate::controller::Faults;
use serde::Serialize;
use std::collections::BTreeMap;

/// |F_mod| above this counts towards t_dur (N; m/s^2 for the double integrator).
pub const T_DUR_THRESHOLD: f64 = 0.5;
/// |p - p_nominal| above this counts towards deviation_s (m).
pub const DEVIATION_THRESHOLD: f64 = 0.002;
/// t_max of eq. (75): the paper's experiments last 10 s (s).
pub const MAE_WINDOW: f64 = 10.0;
/// Slower than this counts towards stall_s (m/s).
pub const STALL_SPEED: f64 = 0.01;
/// Within this of a safety sphere counts towards stall_s (m).
pub const STALL_CLEARANCE: f64 = 0.01;

/// Median, p99 and max of a per-tick quantity.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Stats {
    /// The 0.5-quantile.
    pub median: f64,
    /// The 0.99-quantile.
    pub p99: f64,
    /// The largest value.
    pub max: f64,
}

impl Stats {
    /// Median, p99 and max of `values` (zeros when empty).
    pub fn of(values: &[f64]) -> Stats {
        if values.is_empty() {
            return Stats::default();
        }
        let s = pvi_stats::Summary::of(values);
        Stats {
            median: s.median,
            p99: s.p99,
            max: s.max,
        }
    }
}

/// The metrics of one scenario run (metrics.json).
#[derive(Clone, Debug, Serialize)]
pub struct Metrics {
    /// The scenario's id.
    pub id: String,
    /// Smallest distance to an obstacle's centre (m).
    pub d_min: f64,
    /// |p - p_d| at the end (m).
    pub final_error: f64,
    /// Time F_mod exceeds `t_dur_threshold` (s).
    pub t_dur: f64,
    /// The threshold behind `t_dur` (N).
    pub t_dur_threshold: f64,
    /// Time the controlled run deviates from the nominal one by more than
    /// `DEVIATION_THRESHOLD` (s).
    pub deviation_s: f64,
    /// The first time it does (s; null if never).
    pub deviation_start_s: Option<f64>,
    /// Mean |p - p_nominal| over the run (m), eq. (75), Euclidean norm.
    pub mae_position: f64,
    /// The same over t in [0, `MAE_WINDOW`] s (eq. (75)'s N = f t_max).
    pub mae_position_window: f64,
    /// Mean of |dx| + |dy| + |dz| over the run (m).
    pub mae_position_axis_sum: f64,
    /// The same over t in [0, `MAE_WINDOW`] s.
    pub mae_position_window_axis_sum: f64,
    /// Time slower than `STALL_SPEED` within `STALL_CLEARANCE` of a sphere (s).
    pub stall_s: f64,
    /// Smallest h = |p - p_obs|^2 - D_s^2.
    pub min_h: f64,
    /// Samples inside an obstacle's D_s by more than the 1 mm allowance.
    pub violations: usize,
    /// Smallest distance to an obstacle's surface, D_s taken off (m;
    /// negative inside; null without obstacles).
    pub clearance_min: Option<f64>,
    /// Solve times (us) of one run.
    pub solve_us: Stats,
    /// Tick times (us) of one run.
    pub tick_us: Stats,
    /// Per control period the smallest time over `timing_runs` identical
    /// runs, then the statistics: the cost of the code with the operating
    /// system's interruptions filtered out (`tick_us` itself after one run).
    pub solve_us_best: Stats,
    /// (see `solve_us_best`)
    pub tick_us_best: Stats,
    /// `solve_us_best` over the constrained solves alone: the periods
    /// whose solve held a row or stepped (at least one iteration).
    pub constrained_solve_us_best: Stats,
    /// Controlled runs behind the best-of times.
    pub timing_runs: usize,
    /// How the controlled runs spaced their ticks (`sim::pace`).
    pub pace: &'static str,
    /// Most Newton steps of a tick's solve.
    pub iterations_max: u32,
    /// Ticks whose solve (or the hard one behind the soft fallback) ran
    /// into its iteration bound.
    pub max_iterations_ticks: usize,
    /// Ticks whose QP was not Solved.
    pub non_solved: u64,
    /// Ticks planned by the soft-row QP.
    pub soft_solved: u64,
    /// Ticks with any fault flag.
    pub faults: usize,
    /// Ticks per fault flag.
    pub fault_ticks: BTreeMap<&'static str, usize>,
    /// Largest commanded joint torque (N m).
    pub tau_max: f64,
    /// Largest |c_i(k) - c_i(k-1)| / period over the joints and ticks, c
    /// the command libfranka receives (tau - G) (N m/s).
    pub tau_rate_max: f64,
    /// The same per joint (joints 1-6; joint 7 is locked).
    pub tau_rate_max_per_joint: [f64; 6],
    /// Ticks whose command the interface's rate limiter clamped (0 when
    /// the controller keeps the rate itself, or the limiter is off).
    pub rate_limited_ticks: usize,
    /// Largest |tau_i| / effort_i of any joint at any tick (at most 1 when
    /// every joint stays within its own effort limit).
    pub effort_ratio_max: f64,
    /// Largest |qd_i| / velocity limit_i of the plant's joints (libfranka
    /// stops the robot above 1).
    pub joint_velocity_ratio_max: f64,
    /// How far a plant joint went outside its position range at most (rad;
    /// 0 within every range).
    pub joint_position_excess_max: f64,
    /// Ticks with a non-finite command.
    pub non_finite_outputs: usize,
    /// Control periods simulated.
    pub samples: usize,
}

fn norm3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The mean of `values` (0 when there are none).
fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / count.max(1) as f64
}

/// The largest `value` over `samples` (0 for none: every quantity it serves
/// is at least 0).
pub fn largest(samples: &[Sample], value: impl Fn(&Sample) -> f64) -> f64 {
    samples.iter().map(value).fold(0.0, f64::max)
}

/// Metrics of a run at control period `dt`.
pub fn compute(id: &str, run: &RunResult, dt: f64) -> Metrics {
    let samples = &run.samples[..];
    let mut fault_ticks = BTreeMap::new();
    for (flag, name) in Faults::ALL {
        let count = samples.iter().filter(|s| s.faults.contains(flag)).count();
        if count > 0 {
            fault_ticks.insert(name, count);
        }
    }
    let last = samples.last().cloned().unwrap_or_default();
    let d_min = samples
        .iter()
        .map(|s| s.distance)
        .fold(f64::INFINITY, f64::min);
    let violations = samples.iter().filter(|s| s.clearance < -1e-3).count();
    let clearance_min = samples
        .iter()
        .map(|s| s.clearance)
        .fold(f64::INFINITY, f64::min);
    let f_norm = |s: &Sample| (s.f_mod[0].powi(2) + s.f_mod[1].powi(2) + s.f_mod[2].powi(2)).sqrt();
    let t_dur = samples
        .iter()
        .filter(|s| f_norm(s) > T_DUR_THRESHOLD)
        .count() as f64
        * dt;
    let deviation_s = samples
        .iter()
        .filter(|s| norm3(&s.position, &s.nominal) > DEVIATION_THRESHOLD)
        .count() as f64
        * dt;
    let deviation_start_s = samples
        .iter()
        .find(|s| norm3(&s.position, &s.nominal) > DEVIATION_THRESHOLD)
        .map(|s| s.t);
    let window = || samples.iter().filter(|s| s.t <= MAE_WINDOW);
    let axis_sum = |s: &Sample| {
        (0..3)
            .map(|i| (s.position[i] - s.nominal[i]).abs())
            .sum::<f64>()
    };
    let euclid = |s: &Sample| norm3(&s.position, &s.nominal);
    let stall_s = samples
        .iter()
        .filter(|s| s.clearance < STALL_CLEARANCE && norm3(&s.velocity, &[0.0; 3]) < STALL_SPEED)
        .count() as f64
        * dt;
    let solve: Vec<f64> = samples.iter().map(|s| s.solve_us).collect();
    let tick: Vec<f64> = samples.iter().map(|s| s.tick_us).collect();
    let solve_best: Vec<f64> = samples.iter().map(|s| s.solve_us_best).collect();
    let tick_best: Vec<f64> = samples.iter().map(|s| s.tick_us_best).collect();
    let constrained_best: Vec<f64> = samples
        .iter()
        .filter(|s| s.iterations > 0)
        .map(|s| s.solve_us_best)
        .collect();
    Metrics {
        id: id.to_owned(),
        d_min,
        final_error: norm3(&last.position, &last.reference),
        t_dur,
        t_dur_threshold: T_DUR_THRESHOLD,
        deviation_s,
        deviation_start_s,
        mae_position: mean(samples.iter().map(euclid)),
        mae_position_window: mean(window().map(euclid)),
        mae_position_axis_sum: mean(samples.iter().map(axis_sum)),
        mae_position_window_axis_sum: mean(window().map(axis_sum)),
        stall_s,
        min_h: samples.iter().map(|s| s.h).fold(f64::INFINITY, f64::min),
        violations,
        clearance_min: clearance_min.is_finite().then_some(clearance_min),
        solve_us: Stats::of(&solve),
        tick_us: Stats::of(&tick),
        solve_us_best: Stats::of(&solve_best),
        tick_us_best: Stats::of(&tick_best),
        constrained_solve_us_best: Stats::of(&constrained_best),
        timing_runs: run.timing_runs,
        pace: run.pace.name(),
        iterations_max: samples.iter().map(|s| s.iterations).max().unwrap_or(0),
        max_iterations_ticks: samples.iter().filter(|s| s.stalled).count(),
        non_solved: run.non_solved,
        soft_solved: run.soft_solved,
        faults: samples.iter().filter(|s| s.faults.any()).count(),
        fault_ticks,
        tau_max: largest(samples, |s| s.tau_max),
        tau_rate_max: samples.iter().flat_map(|s| s.tau_rate).fold(0.0, f64::max),
        tau_rate_max_per_joint: std::array::from_fn(|i| {
            samples.iter().map(|s| s.tau_rate[i]).fold(0.0, f64::max)
        }),
        rate_limited_ticks: samples.iter().filter(|s| s.rate_limited).count(),
        effort_ratio_max: largest(samples, |s| s.effort_ratio),
        joint_velocity_ratio_max: largest(samples, |s| s.joint_velocity_ratio),
        joint_position_excess_max: largest(samples, |s| s.joint_position_excess),
        non_finite_outputs: samples.iter().filter(|s| !s.output_finite).count(),
        samples: samples.len(),
    }
}
