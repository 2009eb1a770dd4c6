//! The dry run: a recorded state log (the log.csv of `pvi simulate`, whose
//! q1..q6, qd1..qd6 and f*_meas columns are what the controller read)
//! through the same callback as the real arm, timed, its commands checked
//! against the log's.

use crate::callback::{ArmState, PviCallback};
use pvi::qp::MpcQp;
use pvi::robot::{PandaController, FRANKA_MAX_TORQUE_RATE, FRANKA_PERIOD};
use std::time::Instant;

/// Why a log cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file has no header, or lacks a column.
    #[error("{path}: no column `{column}` (a log.csv of `pvi simulate` has it)")]
    MissingColumn {
        /// The log.
        path: String,
        /// The column.
        column: String,
    },
    /// A value is not a number.
    #[error("{path}: line {line}: column `{column}`: `{value}` is not a number")]
    BadValue {
        /// The log.
        path: String,
        /// 1-based line.
        line: usize,
        /// The column.
        column: String,
        /// What was there.
        value: String,
    },
}

/// One recorded period: the state the controller read and the torque it commanded.
#[derive(Clone, Copy, Debug)]
pub struct Recorded {
    /// The state, joint 7 at the locked angle.
    pub state: ArmState,
    /// The commanded total torques of joints 1-6 (N m, gravity included).
    pub tau: [f64; 6],
}

/// Reads a log.csv; joint 7 is put at `locked_angle`, at rest.
pub fn read_log(path: &str, text: &str, locked_angle: f64) -> Result<Vec<Recorded>, ReplayError> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| ReplayError::MissingColumn {
                path: path.to_owned(),
                column: name.to_owned(),
            })
    };
    let names: Vec<String> = ["time"]
        .iter()
        .map(|s| s.to_string())
        .chain((1..=6).map(|i| format!("q{i}")))
        .chain((1..=6).map(|i| format!("qd{i}")))
        .chain(["fx_meas", "fy_meas", "fz_meas"].map(String::from))
        .chain((1..=6).map(|i| format!("tau{i}")))
        .collect();
    let at: Vec<usize> = names.iter().map(|n| column(n)).collect::<Result<_, _>>()?;
    let mut out = Vec::new();
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let mut v = [0.0; 22];
        for (j, (&col, name)) in at.iter().zip(&names).enumerate() {
            let raw = fields.get(col).copied().unwrap_or("");
            v[j] = raw.parse().map_err(|_| ReplayError::BadValue {
                path: path.to_owned(),
                line: k + 2,
                column: name.clone(),
                value: raw.to_owned(),
            })?;
        }
        let mut state = ArmState {
            time: v[0],
            ..ArmState::default()
        };
        state.q[..6].copy_from_slice(&v[1..7]);
        state.q[6] = locked_angle;
        state.dq[..6].copy_from_slice(&v[7..13]);
        state.f_ext.copy_from_slice(&v[13..16]);
        let mut tau = [0.0; 6];
        tau.copy_from_slice(&v[16..22]);
        out.push(Recorded { state, tau });
    }
    Ok(out)
}

/// What a dry run measured.
#[derive(Clone, Debug)]
pub struct DryRun {
    /// Periods replayed.
    pub ticks: usize,
    /// The callback's time per period, the best of the passes (us).
    pub callback_us: pvi_stats::Summary,
    /// Largest |replayed - logged| commanded torque (N m).
    pub largest_difference: f64,
    /// Largest change of a joint command per period / period (N m/s).
    pub rate_max: f64,
    /// Periods whose command exceeded libfranka's rate (0 when the controller keeps it).
    pub over_rate: usize,
    /// Periods the callback asked to stop.
    pub stops: usize,
}

/// Replays `log` once through each of `controllers` (fresh ones, built
/// alike): each period's time is the best of the passes, the commands are
/// checked on the first.
pub fn dry_run<S: MpcQp>(log: &[Recorded], controllers: Vec<PandaController<S>>) -> DryRun {
    let mut best = vec![f64::INFINITY; log.len()];
    let (mut largest_difference, mut rate_max, mut over_rate, mut stops) = (0.0f64, 0.0f64, 0, 0);
    for (pass, controller) in controllers.into_iter().enumerate() {
        let mut callback = PviCallback::new(controller);
        let mut last = [0.0; 7];
        for (k, r) in log.iter().enumerate() {
            let start = Instant::now();
            let command = callback.tick(&r.state);
            best[k] = best[k].min(start.elapsed().as_secs_f64() * 1e6);
            if pass > 0 {
                continue;
            }
            stops += usize::from(command.stop);
            for i in 0..6 {
                largest_difference = largest_difference.max((command.tick.tau[i] - r.tau[i]).abs());
            }
            let rate = command
                .tau
                .iter()
                .zip(&last)
                .map(|(a, b)| (a - b).abs() / FRANKA_PERIOD)
                .fold(0.0, f64::max);
            rate_max = rate_max.max(rate);
            over_rate += usize::from(rate > FRANKA_MAX_TORQUE_RATE);
            last = command.tau;
        }
    }
    DryRun {
        ticks: log.len(),
        callback_us: pvi_stats::Summary::of(&best),
        largest_difference,
        rate_max,
        over_rate,
        stops,
    }
}
