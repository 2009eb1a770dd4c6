//! The soak: one long run (an hour by default) of the Panda controller on
//! a reference going back and forth past a fixed obstacle, a stream of
//! moving obstacles crossing the path (`period`) and a push repeated every
//! 20 s, summarised minute by minute, so that drift (tracking error,
//! timing, solver outcomes growing over time) shows in the table.

use super::metrics::largest;
use super::run::{run_in_chunks, Sample};
use super::{Scenario, SimError};
use pvi_stats::Summary;
use serde::Serialize;
use std::fmt::Write as _;

/// The soak's scenario for `minutes` of simulated time.
pub fn scenario_text(minutes: f64) -> String {
    let duration = minutes * 60.0;
    format!(
        r#"id = "soak"
description = "{minutes} min back and forth past a fixed obstacle, a moving one crossing every 10 s, a push every 20 s"
robot = "panda"
controller = "pvi"
duration = {duration}
control_period = 0.001
prediction_step = 0.1
gamma = 3.0
predictor = "linear"
stiffness = 150.0
force_noise = 0.5
seed = 3600

[faults]
stale_force_ticks = 20

[reference]
# there in 8 s, held 2 s, back in 8 s, held 2 s: a 20 s cycle
waypoints = [[0.0, 0.45, -0.15, 0.45], [8.0, 0.45, 0.2, 0.45], [10.0, 0.45, 0.2, 0.45], [18.0, 0.45, -0.15, 0.45], [20.0, 0.45, -0.15, 0.45]]
period = 20.0

[[obstacles]]
centre = [0.48, 0.02, 0.45]
radius = 0.05

[[obstacles]]
centre = [0.43, 0.1, 0.62]
radius = 0.04
velocity = [0.0, 0.0, -0.03]
period = 10.0

[push]
profile = "ramp_hold"
amplitude = 15.0
direction = [0.6, 0.0, -0.8]
start = 3.0
ramp = 0.5
duration = 2.0
release = 0.5
period = 20.0
"#
    )
}

/// One minute of the soak.
#[derive(Clone, Debug, Serialize)]
pub struct Minute {
    /// Which minute (0-based).
    pub minute: usize,
    /// Control periods in it.
    pub ticks: usize,
    /// Tick times (us): median, p99, max.
    pub tick_us: [f64; 3],
    /// Solve times (us): median, p99, max.
    pub solve_us: [f64; 3],
    /// Ticks without a plan.
    pub non_solved: usize,
    /// Ticks planned by the soft-row QP.
    pub soft_solved: usize,
    /// Ticks at the iteration bound.
    pub max_iterations: usize,
    /// Samples inside D_s by more than 1 mm.
    pub violations: usize,
    /// Smallest clearance (m).
    pub clearance_min: f64,
    /// RMS of |p - p_d| (m).
    pub tracking_rms: f64,
    /// Largest |F_mod| (N).
    pub f_mod_max: f64,
    /// Largest |qd_i| / velocity limit_i of the plant's joints.
    pub joint_velocity_ratio_max: f64,
    /// How far a plant joint went outside its range at most (rad).
    pub joint_position_excess_max: f64,
}

fn three(values: &[f64]) -> [f64; 3] {
    let s = Summary::of(values);
    [s.median, s.p99, s.max]
}

impl Minute {
    fn of(minute: usize, samples: &[Sample]) -> Minute {
        let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let diff = |a: [f64; 3], b: [f64; 3]| norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]]);
        let tick: Vec<f64> = samples.iter().map(|s| s.tick_us).collect();
        let solve: Vec<f64> = samples.iter().map(|s| s.solve_us).collect();
        let count = |f: &dyn Fn(&Sample) -> bool| samples.iter().filter(|s| f(s)).count();
        let squared: f64 = samples
            .iter()
            .map(|s| diff(s.position, s.reference).powi(2))
            .sum();
        Minute {
            minute,
            ticks: samples.len(),
            tick_us: three(&tick),
            solve_us: three(&solve),
            non_solved: count(&|s| !matches!(s.status, "solved" | "soft_solved")),
            soft_solved: count(&|s| s.status == "soft_solved"),
            max_iterations: count(&|s| s.stalled),
            violations: count(&|s| s.clearance < -1e-3),
            clearance_min: samples
                .iter()
                .map(|s| s.clearance)
                .fold(f64::INFINITY, f64::min),
            tracking_rms: (squared / samples.len().max(1) as f64).sqrt(),
            f_mod_max: samples.iter().map(|s| norm(s.f_mod)).fold(0.0, f64::max),
            joint_velocity_ratio_max: largest(samples, |s| s.joint_velocity_ratio),
            joint_position_excess_max: largest(samples, |s| s.joint_position_excess),
        }
    }
}

/// The header of log.csv: one row per control period.
pub const LOG_HEADER: &str = "time,x,y,z,clearance,status,iterations,solve_us,tick_us";

/// Runs the soak of `minutes`; `log`, when given, receives a log.csv row
/// per control period. The minutes in order.
pub fn run(minutes: f64, log: &mut Option<&mut dyn FnMut(&str)>) -> Result<Vec<Minute>, String> {
    let s = Scenario::parse(&scenario_text(minutes), "soak").map_err(|e| e.to_string())?;
    let per_minute = (60.0 / s.control_period).round() as usize;
    let mut out = Vec::new();
    let mut line = String::new();
    run_in_chunks(&s, per_minute, &mut |samples| {
        if let Some(write) = log.as_mut() {
            for x in &samples {
                line.clear();
                let _ = write!(
                    line,
                    "{:.3},{:.6},{:.6},{:.6},{:.6},{},{},{:.2},{:.2}",
                    x.t,
                    x.position[0],
                    x.position[1],
                    x.position[2],
                    x.clearance,
                    x.status,
                    x.iterations,
                    x.solve_us,
                    x.tick_us
                );
                write(&line);
            }
        }
        out.push(Minute::of(out.len(), &samples));
    })
    .map_err(|e: SimError| e.to_string())?;
    Ok(out)
}

/// The minutes as a Markdown table.
pub fn table(minutes: &[Minute]) -> String {
    let mut t = String::from("| minute | ticks | tick us med / p99 / max | solve us med / p99 / max | no plan | soft | at bound | violations | clearance min [mm] | tracking RMS [mm] | max F_mod [N] | joint velocity / limit | outside a range [rad] |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for m in minutes {
        let _ = writeln!(
            t,
            "| {} | {} | {:.1} / {:.1} / {:.1} | {:.1} / {:.1} / {:.1} | {} | {} | {} | {} | {:.1} | {:.2} | {:.1} | {:.2} | {:.3} |",
            m.minute, m.ticks, m.tick_us[0], m.tick_us[1], m.tick_us[2], m.solve_us[0], m.solve_us[1], m.solve_us[2],
            m.non_solved, m.soft_solved, m.max_iterations, m.violations, m.clearance_min * 1e3, m.tracking_rms * 1e3, m.f_mod_max,
            m.joint_velocity_ratio_max, m.joint_position_excess_max
        );
    }
    t
}
