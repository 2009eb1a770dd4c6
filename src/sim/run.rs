//! Running a scenario: the controlled run and the nominal, unperturbed run
//! (no barrier) side by side, sampled every control period.

use super::error::SimError;
use super::scenario::{ControllerKind, Robot, Scenario};
use crate::barrier::Obstacle;
use crate::controller::{CartesianMpc, Faults, Settings, Trajectory};
use crate::impedance::{continuous_model, discretise, Gains};
use crate::panda::{ik, Panda, PandaParams};
use crate::qp::{
    Di2dQp, MpcQp, PandaOneStepGainsQp, PandaOneStepQp, PandaPviRate4SafeQp, PandaPviRateN20SafeQp,
    PandaPviRateN40SafeQp, PandaPviRateN5SafeQp, PandaPviRateSafeQp, PandaPviSafeQp,
};
use crate::robot::{PandaController, RotationalGains};
use crate::sim::pace::{Clock, Pace};
use crate::sim::session::PandaSession;
use crate::sim::Plant;
use nalgebra::{Matrix2, Matrix3, SVector, Vector3, Vector6};
use std::time::Instant;

/// One control period of a run (positions padded to 3-D for the 2-D case).
#[derive(Clone, Debug, Default)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Flange (or mass) position (m).
    pub position: [f64; 3],
    /// Velocity (m/s).
    pub velocity: [f64; 3],
    /// Reference p_d(t) (m).
    pub reference: [f64; 3],
    /// The same time's position in the nominal run (filled by [`run`]).
    pub nominal: [f64; 3],
    /// Commanded Cartesian force F_t (N).
    pub force: [f64; 3],
    /// F_mod (N).
    pub f_mod: [f64; 3],
    /// The true external force (N).
    pub f_ext: [f64; 3],
    /// Smallest h over the obstacles.
    pub h: f64,
    /// Smallest distance to an obstacle's centre (m).
    pub distance: f64,
    /// Smallest distance to an obstacle's surface, distance to the centre
    /// less D_s (m): negative inside a safety distance.
    pub clearance: f64,
    /// The solve's status name.
    pub status: &'static str,
    /// Newton steps of the solve.
    pub iterations: u32,
    /// The solve ran into its iteration bound (`Record::stalled`).
    pub stalled: bool,
    /// Solve time (us).
    pub solve_us: f64,
    /// Whole tick time (us).
    pub tick_us: f64,
    /// The smallest `solve_us` of this control period over the timing runs
    /// of [`run_timed`] (`solve_us` itself after one run).
    pub solve_us_best: f64,
    /// The same for `tick_us`.
    pub tick_us_best: f64,
    /// What went wrong this tick.
    pub faults: Faults,
    /// Largest commanded joint torque magnitude (N m; 0 for the double integrator).
    pub tau_max: f64,
    /// Largest |tau_i| / effort_i over the joints (Panda): at most 1 when
    /// every joint is within its own limit. 0 for the double integrator.
    pub effort_ratio: f64,
    /// Largest |qd_i| / velocity limit_i over the joints, of the plant's true
    /// velocity (Panda; libfranka stops the robot above 1). 0 for the
    /// double integrator.
    pub joint_velocity_ratio: f64,
    /// How far the plant's joint furthest outside its position range is
    /// beyond it (rad; 0 within every range; libfranka stops the robot
    /// above 0). 0 for the double integrator.
    pub joint_position_excess: f64,
    /// Commanded torques of the six driven joints (N m; zeros for the
    /// double integrator).
    pub tau: [f64; 6],
    /// |c_k - c_{k-1}| / control period per joint, c = tau - G(q) the
    /// command libfranka receives (N m/s; from zero at the first tick, as
    /// libfranka's): what the interface's rate limiter sees.
    pub tau_rate: [f64; 6],
    /// The torques the arm received after the interface (N m; zeros for
    /// the double integrator).
    pub tau_applied: [f64; 6],
    /// The interface's rate limiter clamped this tick's command.
    pub rate_limited: bool,
    /// What the controller read: joint angles (rad), velocities (rad/s)
    /// and the force sensor (N), noise and faults included (zeros for the
    /// double integrator). A recorded state log for a dry run.
    pub q_measured: [f64; 6],
    /// (see `q_measured`)
    pub qd_measured: [f64; 6],
    /// (see `q_measured`)
    pub f_measured: [f64; 3],
    /// Every commanded value was finite.
    pub output_finite: bool,
}

/// The controlled and nominal runs of a scenario.
pub struct RunResult {
    /// One sample per control period.
    pub samples: Vec<Sample>,
    /// Ticks whose QP was not Solved.
    pub non_solved: u64,
    /// Ticks planned by the soft-row QP.
    pub soft_solved: u64,
    /// Controlled runs behind `solve_us_best` and `tick_us_best`.
    pub timing_runs: usize,
    /// How the controlled runs spaced their ticks (the nominal run is free).
    pub pace: Pace,
}

pub(crate) fn pad<const D: usize>(v: &SVector<f64, D>) -> [f64; 3] {
    let mut out = [0.0; 3];
    for i in 0..D.min(3) {
        out[i] = v[i];
    }
    out
}

/// The smallest distance from p to an obstacle's centre, and to its
/// surface (the distance less D_s), at time t.
pub(crate) fn distances<const D: usize>(
    obstacles: &[Obstacle<D>],
    p: &SVector<f64, D>,
    t: f64,
) -> (f64, f64) {
    obstacles
        .iter()
        .fold((f64::INFINITY, f64::INFINITY), |(d, c), o| {
            let distance = o.distance(p, t);
            (d.min(distance), c.min(distance - o.radius))
        })
}

fn vec_of<const D: usize>(v: &[f64]) -> SVector<f64, D> {
    SVector::<f64, D>::from_iterator(v.iter().copied())
}

fn obstacles<const D: usize>(s: &Scenario) -> Vec<Obstacle<D>> {
    s.obstacles
        .iter()
        .map(|o| Obstacle {
            centre: vec_of(&o.centre),
            velocity: o.velocity.as_ref().map_or(SVector::zeros(), |v| vec_of(v)),
            radius: o.radius,
        })
        .collect()
}

fn trajectory<const D: usize>(s: &Scenario) -> Result<Trajectory<D>, SimError> {
    let points: Vec<(f64, SVector<f64, D>)> = s
        .reference
        .waypoints
        .iter()
        .map(|w| (w[0], vec_of(&w[1..])))
        .collect();
    Trajectory::new(&points)
        .map(|t| t.repeating(s.reference.period))
        .map_err(|source| SimError::Reference {
            scenario: s.id.clone(),
            source,
        })
}

fn settings<const D: usize>(s: &Scenario) -> Settings<D> {
    Settings {
        gains: Gains {
            stiffness: SVector::repeat(s.stiffness),
            damping: SVector::repeat(s.damping),
        },
        gamma: s.gamma,
        prediction_step: s.prediction_step,
        predictor: s.predictor,
        f_mod_limit: s.f_mod_limit,
        planning_margin: s.planning_margin,
        stale_force_ticks: s.faults.stale_force_ticks,
        absolute_damping: s.absolute_damping,
        acceleration_metric: s.acceleration_metric,
        // the Panda controller sets it every tick from its Jacobian
        f_mod_rate_limit: 0.0,
        barrier: s.barrier,
        gain_variation: s.gain_variation,
        warm_start: s.warm_start,
        model_error_time_constant: s.model_error_time_constant,
    }
}

/// F_mod's share of the torque-rate budget (`PandaController::f_mod_rate_share`)
/// when the controller keeps the rate: the rest is left to the impedance
/// and rotation terms. With the Panda's lever arms (at most 1.6 m) it is at
/// least 350 N/s, the rate the PVI QP's rows (35 N per 0.1 s stage) plan with.
pub const F_MOD_RATE_SHARE: f64 = 0.56;

/// The external force at t: the operator's push.
pub(crate) fn push_force<const D: usize>(s: &Scenario, t: f64) -> SVector<f64, D> {
    match &s.push {
        Some(p) => vec_of::<D>(&p.direction) * p.magnitude(t),
        None => SVector::zeros(),
    }
}

/// Obstacles that jump in [t, t + dt): (index, obstacle after the jump).
/// An obstacle jumps at its `jump.time`, and one with a `period` back to
/// its first centre at every multiple of the period (moving on from there).
pub(crate) fn jumps_at<const D: usize>(
    s: &Scenario,
    t: f64,
    dt: f64,
) -> impl Iterator<Item = (usize, Obstacle<D>)> + '_ {
    s.obstacles.iter().enumerate().filter_map(move |(i, o)| {
        let velocity = o.velocity.as_ref().map_or(SVector::zeros(), |v| vec_of(v));
        // the centre given at time `at`: Obstacle keeps the centre at t = 0
        let placed = |centre: SVector<f64, D>, at: f64| Obstacle {
            centre: centre - velocity * at,
            velocity,
            radius: o.radius,
        };
        if let Some(j) = o.jump.as_ref().filter(|j| j.time >= t && j.time < t + dt) {
            return Some((i, placed(vec_of(&j.centre), 0.0)));
        }
        let phase = if o.period > 0.0 {
            t % o.period
        } else {
            f64::INFINITY
        };
        (t > 0.0 && phase < dt - 1e-12).then(|| (i, placed(vec_of(&o.centre), t - phase)))
    })
}

/// The joint angles with the flange at `p0` pointing down as in Franka's
/// ready pose, found from that pose, and the orientation (the one the
/// rotational impedance holds): where every Panda scenario starts.
pub fn start_pose(
    model: &Panda<6>,
    p0: &Vector3<f64>,
) -> Result<(SVector<f64, 6>, Matrix3<f64>), ik::IkError> {
    let ready = SVector::<f64, 6>::from([
        0.0,
        -std::f64::consts::FRAC_PI_4,
        0.0,
        -3.0 * std::f64::consts::FRAC_PI_4,
        0.0,
        std::f64::consts::FRAC_PI_2,
    ]);
    let (_, orientation) = model.flange_pose(&ready);
    let q0 = ik::solve_locked(model, p0, &orientation, &ready)?;
    Ok((q0, orientation))
}

/// The Panda controller a scenario describes, around solver `S`, and its
/// start pose: the flange at the first waypoint, pointing down as in
/// Franka's ready pose (the orientation the rotational impedance holds).
/// What `pvi simulate` runs and the real-robot front end
/// (examples/franka) drives.
pub fn panda_controller<S: MpcQp + Default>(
    s: &Scenario,
    with_obstacles: bool,
) -> Result<(PandaController<S>, SVector<f64, 6>), SimError> {
    let reference = trajectory::<3>(s)?;
    let obstacles = if with_obstacles {
        obstacles::<3>(s)
    } else {
        Vec::new()
    };
    let mpc =
        CartesianMpc::<S, 3, 6, 9>::new(S::default(), settings::<3>(s), reference, &obstacles)
            .map_err(|source| SimError::Controller {
                scenario: s.id.clone(),
                source,
            })?;
    let controller_model = Panda::locked();
    let (p0, _) = reference.at(0.0);
    let (q0, orientation) =
        start_pose(&controller_model, &p0).map_err(|source| SimError::StartPose {
            scenario: s.id.clone(),
            source,
        })?;
    let rotational = RotationalGains {
        stiffness: s.rotational_stiffness,
        damping: 2.0 * s.rotational_stiffness.sqrt(),
    };
    let mut controller = PandaController::new(controller_model, mpc, rotational, orientation);
    controller.torque_rate_limit = s.torque_rate_limit;
    let guard = &mut controller.joint_guard;
    (guard.time_constant, guard.onset) = s.velocity_guard;
    (guard.zone, guard.frequency) = s.position_guard;
    // the ramp goes with the PVI QP's rate rows; the baseline is only clamped
    if s.controller == ControllerKind::Pvi {
        controller.f_mod_rate_share = F_MOD_RATE_SHARE;
    }
    Ok((controller, q0))
}

fn simulate_panda<S: MpcQp + Default>(
    s: &Scenario,
    with_obstacles: bool,
    pace: Pace,
    chunk: &mut Chunks<'_>,
) -> Result<RunResult, SimError> {
    let (mut session, q0) = PandaSession::<S>::new(s, with_obstacles)?;
    let plant_params = PandaParams::load(s.inertials)?;
    let mut plant = Plant::new(
        Panda::<6>::with_params(plant_params, session.controller.model.locked_angle),
        q0,
    );
    plant.friction = s.plant_friction;
    plant.torque_lag = s.plant_torque_lag;
    let clock = Clock::start(pace, s.control_period);
    let steps = session.steps();
    for k in 0..steps {
        clock.wait_for(k);
        let (tau, f_true) = session.tick(k, &plant.q, &plant.qd);
        let wrench = Vector6::new(f_true.x, f_true.y, f_true.z, 0.0, 0.0, 0.0);
        let report = plant.step(&tau, &wrench, s.control_period);
        if report.numerical_failure {
            return Err(SimError::Diverged {
                scenario: s.id.clone(),
                t: k as f64 * s.control_period,
            });
        }
        if let Some((every, on_chunk)) = chunk {
            if (k + 1) % *every == 0 || k + 1 == steps {
                on_chunk(session.take_samples());
            }
        }
    }
    Ok(session.finish(pace))
}

/// Every so many periods, the samples since the last chunk (a long run
/// handed over piece by piece; None keeps them all in the result).
type Chunks<'a> = Option<(usize, &'a mut dyn FnMut(Vec<Sample>))>;

/// The controlled run of a Panda scenario handed to `on_chunk` every
/// `every` periods (and at the end), so that an hour-long run keeps its
/// memory flat: the returned result holds the counts, not the samples.
pub fn run_in_chunks(
    s: &Scenario,
    every: usize,
    on_chunk: &mut dyn FnMut(Vec<Sample>),
) -> Result<RunResult, SimError> {
    simulate(s, true, Pace::Free, &mut Some((every.max(1), on_chunk)))
}

/// The double integrator: unit mass, Lambda_inv = I, Xi = 0, plant stepped
/// exactly by the same zero-order hold as the controller's model.
fn simulate_di2d(s: &Scenario, with_obstacles: bool, pace: Pace) -> Result<RunResult, SimError> {
    let reference = trajectory::<2>(s)?;
    let obstacles = if with_obstacles {
        obstacles::<2>(s)
    } else {
        Vec::new()
    };
    let set = settings::<2>(s);
    let mut mpc =
        CartesianMpc::<Di2dQp, 2, 4, 6>::new(Di2dQp::default(), set, reference, &obstacles)
            .map_err(|source| SimError::Controller {
                scenario: s.id.clone(),
                source,
            })?;
    let (a, b) = continuous_model::<2, 4>(&Matrix2::identity(), &Matrix2::zeros(), &set.gains);
    let (phi, gamma) = discretise::<4, 2, 6>(&a, &b, s.control_period).ok_or_else(|| {
        SimError::Discretisation {
            scenario: s.id.clone(),
        }
    })?;
    // Start at rest on the first waypoint: dp = 0, dpd = v_d(0).
    let (_, v0) = reference.at(1e-9);
    let mut x = SVector::<f64, 4>::new(0.0, 0.0, v0[0], v0[1]);
    let steps = (s.duration / s.control_period).round() as usize;
    let mut samples = Vec::with_capacity(steps);
    let clock = Clock::start(pace, s.control_period);
    for k in 0..steps {
        let t = k as f64 * s.control_period;
        if with_obstacles {
            for (i, o) in jumps_at::<2>(s, t, s.control_period) {
                mpc.update_obstacle(i, o);
            }
        }
        let (p_d, v_d) = mpc.reference.at(t);
        let p = p_d - SVector::<f64, 2>::new(x[0], x[1]);
        let v = v_d - SVector::<f64, 2>::new(x[2], x[3]);
        let f_ext = push_force::<2>(s, t);
        clock.wait_for(k);
        let start = Instant::now();
        let r = mpc.step(t, &p, &v, &Matrix2::identity(), &Matrix2::zeros(), &f_ext);
        let tick_us = start.elapsed().as_secs_f64() * 1e6;
        let (distance, clearance) = distances(mpc.obstacles(), &p, t);
        let u = r.f_mod + f_ext + mpc.damping_offset(t);
        samples.push(Sample {
            t,
            position: pad(&p),
            velocity: pad(&v),
            reference: pad(&p_d),
            nominal: [0.0; 3],
            force: pad(&(mpc.impedance_force(t, &p, &v) + r.f_mod)),
            f_mod: pad(&r.f_mod),
            f_ext: pad(&f_ext),
            h: r.h,
            distance,
            clearance,
            status: r.status.name(),
            iterations: r.iterations,
            stalled: r.stalled,
            solve_us: r.solve_us,
            tick_us,
            solve_us_best: r.solve_us,
            tick_us_best: tick_us,
            faults: r.faults,
            tau_max: 0.0,
            effort_ratio: 0.0,
            joint_velocity_ratio: 0.0,
            joint_position_excess: 0.0,
            tau: [0.0; 6],
            tau_rate: [0.0; 6],
            tau_applied: [0.0; 6],
            rate_limited: false,
            q_measured: [0.0; 6],
            qd_measured: [0.0; 6],
            f_measured: [0.0; 3],
            output_finite: r.f_mod.iter().all(|v| v.is_finite()),
        });
        // The reference moves at constant velocity within a segment, so the
        // error dynamics are exactly x+ = Phi x + Gamma u.
        x = phi * x + gamma * u;
    }
    Ok(RunResult {
        samples,
        non_solved: mpc.non_solved,
        soft_solved: mpc.soft_solved,
        timing_runs: 1,
        pace,
    })
}

/// Which generated solver a Panda scenario's controller drives (the
/// simulator's choice, and the Python package's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PandaSolver {
    /// `PandaPviRateSafeQp`: with a torque-rate limit, the QP's input-rate
    /// rows keep F_mod smooth.
    PviRate,
    /// `PandaPviRate4SafeQp`: `PviRate` with four barrier rows, for a
    /// scenario with two to four obstacles.
    PviRate4,
    /// `PandaPviSafeQp`: the paper's QP (`torque_rate_limit = 0`).
    Pvi,
    /// `PviRate` at another horizon than 10 (scenario key `horizon`).
    PviRateAt(Horizon),
    /// `PandaOneStepQp`: the baseline plans one period ahead, so it has no
    /// rate rows; the controller clamps its torque to the rate
    /// (`Faults::RATE_LIMITED`).
    OneStep,
    /// `PandaOneStepGainsQp`: the 1-step baseline varying the impedance
    /// gains (scenario key `modification = "gains"`).
    OneStepGains,
}

/// The horizons other than 10 with a generated `PviRate` solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Horizon {
    /// N = 5.
    N5,
    /// N = 20.
    N20,
    /// N = 40.
    N40,
}

impl PandaSolver {
    /// The solver of `s`'s controller (the scenario's check has made sure a
    /// `horizon` other than 10 comes with one obstacle and the rate rows).
    pub fn of(s: &Scenario) -> PandaSolver {
        let at = match s.horizon {
            Some(5) => Some(Horizon::N5),
            Some(20) => Some(Horizon::N20),
            Some(40) => Some(Horizon::N40),
            _ => None,
        };
        match (s.controller, s.torque_rate_limit > 0.0, at) {
            (ControllerKind::Pvi, true, Some(horizon)) => PandaSolver::PviRateAt(horizon),
            (ControllerKind::Pvi, true, None) if s.obstacles.len() > 1 => PandaSolver::PviRate4,
            (ControllerKind::Pvi, true, None) => PandaSolver::PviRate,
            (ControllerKind::Pvi, false, _) => PandaSolver::Pvi,
            (ControllerKind::OneStep, _, _) if s.gain_variation => PandaSolver::OneStepGains,
            (ControllerKind::OneStep, _, _) => PandaSolver::OneStep,
        }
    }
}

fn simulate(
    s: &Scenario,
    with_obstacles: bool,
    pace: Pace,
    chunk: &mut Chunks<'_>,
) -> Result<RunResult, SimError> {
    if s.robot == Robot::DoubleIntegrator {
        return simulate_di2d(s, with_obstacles, pace);
    }
    match PandaSolver::of(s) {
        PandaSolver::PviRate => {
            simulate_panda::<PandaPviRateSafeQp>(s, with_obstacles, pace, chunk)
        }
        PandaSolver::PviRate4 => {
            simulate_panda::<PandaPviRate4SafeQp>(s, with_obstacles, pace, chunk)
        }
        PandaSolver::PviRateAt(Horizon::N5) => {
            simulate_panda::<PandaPviRateN5SafeQp>(s, with_obstacles, pace, chunk)
        }
        PandaSolver::PviRateAt(Horizon::N20) => {
            simulate_panda::<PandaPviRateN20SafeQp>(s, with_obstacles, pace, chunk)
        }
        PandaSolver::PviRateAt(Horizon::N40) => {
            simulate_panda::<PandaPviRateN40SafeQp>(s, with_obstacles, pace, chunk)
        }
        PandaSolver::Pvi => simulate_panda::<PandaPviSafeQp>(s, with_obstacles, pace, chunk),
        PandaSolver::OneStep => simulate_panda::<PandaOneStepQp>(s, with_obstacles, pace, chunk),
        PandaSolver::OneStepGains => {
            simulate_panda::<PandaOneStepGainsQp>(s, with_obstacles, pace, chunk)
        }
    }
}

/// Runs the scenario and its nominal (no-barrier) twin.
pub fn run(s: &Scenario) -> Result<RunResult, SimError> {
    run_timed(s, 1, Pace::Free)
}

/// [`run`], with the controlled run repeated until there are `timing_runs`
/// of them (at least one). The simulation is deterministic (seeded noise,
/// no wall-clock input), so every repeat must reproduce the first run's
/// samples bit for bit, and each control period's `solve_us_best` and
/// `tick_us_best` are its smallest times over the runs. A preemption by
/// the operating system lands on one run's tick, not on the same tick of
/// every run; what the code itself costs in its worst control period
/// shows in every run, so it survives the minimum. The controlled runs
/// are paced by `pace`, the nominal one is not (its times are not reported).
pub fn run_timed(s: &Scenario, timing_runs: usize, pace: Pace) -> Result<RunResult, SimError> {
    let nominal = simulate(s, false, Pace::Free, &mut None)?;
    let mut result = run_controlled(s, timing_runs, pace)?;
    for (a, b) in result.samples.iter_mut().zip(&nominal.samples) {
        a.nominal = b.position;
    }
    Ok(result)
}

/// The controlled run of [`run_timed`] alone (no nominal twin: `nominal`
/// stays zero), repeated `timing_runs` times for the best-of times.
pub fn run_controlled(s: &Scenario, timing_runs: usize, pace: Pace) -> Result<RunResult, SimError> {
    let mut result = simulate(s, true, pace, &mut None)?;
    for run in 2..=timing_runs {
        let repeat = simulate(s, true, pace, &mut None)?;
        for (a, b) in result.samples.iter_mut().zip(&repeat.samples) {
            if !same_motion(a, b) {
                return Err(SimError::NotDeterministic {
                    scenario: s.id.clone(),
                    run,
                    t: a.t,
                });
            }
            a.solve_us_best = a.solve_us_best.min(b.solve_us);
            a.tick_us_best = a.tick_us_best.min(b.tick_us);
        }
        result.timing_runs = run;
    }
    Ok(result)
}

/// The two samples record the same motion and the same solver outcome (bit
/// for bit: the same inputs must give the same floating-point results).
fn same_motion(a: &Sample, b: &Sample) -> bool {
    let bits = |v: &[f64; 3]| v.map(f64::to_bits);
    a.t == b.t
        && bits(&a.position) == bits(&b.position)
        && bits(&a.f_mod) == bits(&b.f_mod)
        && a.status == b.status
        && a.iterations == b.iterations
}
