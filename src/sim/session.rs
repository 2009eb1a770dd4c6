//! One controlled run of a Panda scenario, period by period, with the
//! plant outside: what the controller reads (the plant's state with the
//! scenario's sensor noise and faults), its tick, the robot interface, and
//! the sample of the log. `pvi simulate` drives it with the project's
//! plant; the MuJoCo runner (examples/mujoco) with MuJoCo's, through the
//! Python package.

use super::error::SimError;
use super::interface::TorqueInterface;
use super::run::{distances, jumps_at, pad, panda_controller, push_force, RunResult, Sample};
use super::scenario::Scenario;
use crate::panda::PandaParams;
use crate::qp::MpcQp;
use crate::robot::PandaController;
use crate::sim::Pace;
use nalgebra::{SVector, Vector3};
use std::time::Instant;

/// The controller, the interface and the log of one run.
pub struct PandaSession<S: MpcQp> {
    /// The scenario's controller.
    pub controller: PandaController<S>,
    scenario: Scenario,
    with_obstacles: bool,
    interface: TorqueInterface<6>,
    efforts: [f64; 6],
    joint_velocity_limits: [f64; 6],
    /// Each joint's position range (rad).
    joint_ranges: [(f64, f64); 6],
    noise: pvi_stats::Rng,
    held_force: Option<Vector3<f64>>,
    previous_command: SVector<f64, 6>,
    /// The joint-velocity measurement's first-order filter state.
    filtered_velocity: Option<SVector<f64, 6>>,
    samples: Vec<Sample>,
}

impl<S: MpcQp + Default> PandaSession<S> {
    /// The session and the start pose q0 (the flange at the first waypoint).
    pub fn new(s: &Scenario, with_obstacles: bool) -> Result<(Self, SVector<f64, 6>), SimError> {
        let (controller, q0) = panda_controller::<S>(s, with_obstacles)?;
        let params = PandaParams::load(s.inertials)?;
        let efforts: [f64; 6] = std::array::from_fn(|i| params.joints[i].effort);
        let joint_velocity_limits: [f64; 6] = std::array::from_fn(|i| params.joints[i].velocity);
        let joint_ranges =
            std::array::from_fn(|i| (params.joints[i].lower, params.joints[i].upper));
        let mut interface = TorqueInterface::new(efforts);
        interface.limit_rate = s.interface_limit_rate;
        let session = PandaSession {
            controller,
            scenario: s.clone(),
            with_obstacles,
            interface,
            efforts,
            joint_velocity_limits,
            joint_ranges,
            noise: pvi_stats::Rng::new(s.seed),
            held_force: None,
            previous_command: SVector::zeros(),
            filtered_velocity: None,
            samples: Vec::with_capacity(Self::steps_of(s)),
        };
        Ok((session, q0))
    }
}

impl<S: MpcQp> PandaSession<S> {
    fn steps_of(s: &Scenario) -> usize {
        (s.duration / s.control_period).round() as usize
    }

    /// Control periods in the scenario.
    pub fn steps(&self) -> usize {
        Self::steps_of(&self.scenario)
    }

    /// Period k with the arm at (q, qd): the joint torques the arm
    /// receives (after the interface) and the true external force on the
    /// flange (the operator's push), which the plant applies.
    pub fn tick(
        &mut self,
        k: usize,
        q: &SVector<f64, 6>,
        qd: &SVector<f64, 6>,
    ) -> (SVector<f64, 6>, Vector3<f64>) {
        let s = &self.scenario;
        let t = k as f64 * s.control_period;
        if self.with_obstacles {
            for (i, o) in jumps_at::<3>(s, t, s.control_period) {
                self.controller.mpc.update_obstacle(i, o);
            }
        }
        let noise = &mut self.noise;
        let f_true = push_force::<3>(s, t);
        let mut f_meas =
            f_true + Vector3::new(noise.normal(), noise.normal(), noise.normal()) * s.force_noise;
        // A dropout freezes the reading at its value when it starts.
        match s.faults.force_dropout {
            Some([a, b]) if t >= a && t < b => f_meas = *self.held_force.get_or_insert(f_meas),
            _ => self.held_force = None,
        }
        let q_meas = q + SVector::<f64, 6>::from_fn(|_, _| noise.normal()) * s.faults.joint_noise;
        let mut qd_meas =
            qd + SVector::<f64, 6>::from_fn(|_, _| noise.normal()) * s.faults.joint_velocity_noise;
        if s.velocity_filter > 0.0 {
            // backward Euler of tau y' = x - y, started at the first reading
            let alpha = s.control_period / (s.velocity_filter + s.control_period);
            let y = self.filtered_velocity.get_or_insert(qd_meas);
            *y += (qd_meas - *y) * alpha;
            qd_meas = *y;
        }
        let start = Instant::now();
        let tick = self.controller.step(t, &q_meas, &qd_meas, &f_meas);
        let tick_us = start.elapsed().as_secs_f64() * 1e6;
        let applied = self.interface.apply(&tick.tau, &tick.gravity);
        let command = tick.tau - tick.gravity;
        let (p_d, _) = self.controller.mpc.reference.at(t);
        let (distance, clearance) = distances(self.controller.mpc.obstacles(), &tick.position, t);
        self.samples.push(Sample {
            t,
            position: pad(&tick.position),
            velocity: pad(&tick.velocity),
            reference: pad(&p_d),
            nominal: [0.0; 3],
            force: pad(&tick.force),
            f_mod: pad(&tick.record.f_mod),
            f_ext: pad(&f_true),
            h: tick.record.h,
            distance,
            clearance,
            status: tick.record.status.name(),
            iterations: tick.record.iterations,
            stalled: tick.record.stalled,
            solve_us: tick.record.solve_us,
            tick_us,
            solve_us_best: tick.record.solve_us,
            tick_us_best: tick_us,
            faults: tick.record.faults,
            tau_max: tick.tau.amax(),
            effort_ratio: largest_ratio(&tick.tau, &self.efforts),
            joint_velocity_ratio: largest_ratio(qd, &self.joint_velocity_limits),
            joint_position_excess: largest_excess(q, &self.joint_ranges),
            output_finite: tick.tau.iter().all(|v| v.is_finite()),
            tau: tick.tau.into(),
            tau_rate: ((command - self.previous_command).abs() / s.control_period).into(),
            tau_applied: applied.tau.into(),
            rate_limited: applied.rate_limited,
            q_measured: q_meas.into(),
            qd_measured: qd_meas.into(),
            f_measured: f_meas.into(),
        });
        self.previous_command = command;
        (applied.tau, f_true)
    }

    /// The samples since the last call (a long run keeps its memory flat).
    pub fn take_samples(&mut self) -> Vec<Sample> {
        std::mem::take(&mut self.samples)
    }

    /// The run so far, paced as `pace` says.
    pub fn finish(self, pace: Pace) -> RunResult {
        RunResult {
            samples: self.samples,
            non_solved: self.controller.mpc.non_solved,
            soft_solved: self.controller.mpc.soft_solved,
            timing_runs: 1,
            pace,
        }
    }
}

/// max_i of how far q_i is outside [lower_i, upper_i] (0 within every range).
fn largest_excess(q: &SVector<f64, 6>, ranges: &[(f64, f64); 6]) -> f64 {
    q.iter()
        .zip(ranges)
        .map(|(x, (lower, upper))| (lower - x).max(x - upper))
        .fold(0.0, f64::max)
}

/// max_i |v_i| / limit_i: at most 1 when every joint is within its limit.
fn largest_ratio(v: &SVector<f64, 6>, limits: &[f64; 6]) -> f64 {
    v.iter()
        .zip(limits)
        .map(|(x, limit)| x.abs() / limit)
        .fold(0.0, f64::max)
}
