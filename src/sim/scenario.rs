//! Scenario files (TOML): robot, controller, reference, obstacles, operator
//! push, noise. The built-in ones live in `scenarios/` and are embedded; a
//! user copies one and changes it.

use crate::barrier::{BarrierForm, Linearisation};
use crate::joint_guard::{
    POSITION_GUARD_FREQUENCY, POSITION_GUARD_ZONE, VELOCITY_GUARD_ONSET,
    VELOCITY_GUARD_TIME_CONSTANT,
};
use crate::panda::InertialSet;
use crate::prediction::Predictor;
use crate::sim::friction::Friction;
use checks::{check_faults, check_geometry, check_numbers, choice, plant_friction};
use serde::Deserialize;

mod checks;

/// Which plant and controller dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Robot {
    /// The locked Panda at the control period, RK4 plant.
    Panda,
    /// The 2-D double integrator of the paper's section V (unit mass, exact ZOH plant).
    DoubleIntegrator,
}

/// Which generated solver drives the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerKind {
    /// The PVI controller (N = 10).
    Pvi,
    /// The 1-step baseline (N = 1).
    OneStep,
}

/// The operator's push on the flange.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// "half_sine": f(t) = amplitude sin(pi (t - start) / duration) on [start, start + duration];
    /// "ramp_hold": linear from 0 to amplitude over `ramp`, held, and back to 0
    /// over the last `release` seconds (0: let go at once).
    pub profile: String,
    /// Peak force (N).
    pub amplitude: f64,
    /// Unit direction of the force.
    pub direction: Vec<f64>,
    /// When the push starts (s).
    pub start: f64,
    /// How long it lasts (s).
    pub duration: f64,
    /// "ramp_hold": the ramp's length (s).
    #[serde(default)]
    pub ramp: f64,
    /// "ramp_hold": the release's length (s).
    #[serde(default)]
    pub release: f64,
    /// The push repeats every `period` seconds from `start` (0: once).
    #[serde(default)]
    pub period: f64,
}

impl Push {
    /// Magnitude at time t.
    pub fn magnitude(&self, t: f64) -> f64 {
        let mut s = t - self.start;
        if self.period > 0.0 && s > 0.0 {
            s %= self.period;
        }
        if s < 0.0 || s > self.duration {
            return 0.0;
        }
        match self.profile.as_str() {
            "half_sine" => self.amplitude * (std::f64::consts::PI * s / self.duration).sin(),
            _ => {
                let up = if self.ramp > 0.0 {
                    (s / self.ramp).min(1.0)
                } else {
                    1.0
                };
                let down = if self.release > 0.0 {
                    ((self.duration - s) / self.release).min(1.0)
                } else {
                    1.0
                };
                self.amplitude * up.min(down)
            }
        }
    }
}

/// An obstacle as the scenario file gives it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Centre at t = 0 (m).
    pub centre: Vec<f64>,
    /// Safety distance D_s (m).
    pub radius: f64,
    /// Constant velocity (m/s); at rest when absent.
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    /// The obstacle jumps (perception re-detects it elsewhere) at this time.
    #[serde(default)]
    pub jump: Option<Jump>,
    /// A moving obstacle is re-detected at `centre` every `period` seconds
    /// (a stream of objects crossing the workspace; 0: never).
    #[serde(default)]
    pub period: f64,
}

/// A sudden move of an obstacle: at `time` its centre becomes `centre`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Jump {
    /// When it jumps (s).
    pub time: f64,
    /// Where its centre goes (m).
    pub centre: Vec<f64>,
}

/// Sensor faults injected into what the controller reads (`[faults]`).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// Standard deviation of Gaussian noise on each joint angle reading (rad).
    #[serde(default)]
    pub joint_noise: f64,
    /// Standard deviation of noise on each joint velocity reading (rad/s).
    #[serde(default)]
    pub joint_velocity_noise: f64,
    /// [start, end): the force reading freezes at its value at `start`.
    #[serde(default)]
    pub force_dropout: Option<[f64; 2]>,
    /// The controller's stale-force check (periods; 0 = off).
    #[serde(default)]
    pub stale_force_ticks: u32,
}

/// The reference trajectory as the scenario file gives it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// [t, x, y(, z)] rows, times increasing.
    pub waypoints: Vec<Vec<f64>>,
    /// The waypoints repeat every `period` seconds (0: the last one is held).
    #[serde(default)]
    pub period: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    id: String,
    description: String,
    robot: String,
    controller: String,
    duration: f64,
    control_period: f64,
    prediction_step: f64,
    gamma: f64,
    predictor: String,
    stiffness: f64,
    damping: Option<f64>,
    rotational_stiffness: Option<f64>,
    force_noise: Option<f64>,
    seed: Option<u64>,
    inertials: Option<String>,
    /// Joint friction in the plant (Panda only; the controller does not model
    /// it): false / "none", true / "smooth" or "sticking".
    plant_friction: Option<toml::Value>,
    /// The plant's torque-tracking lag (s, first order; default 0).
    plant_torque_lag: Option<f64>,
    f_mod_limit: Option<f64>,
    planning_margin: Option<f64>,
    /// The robot interface's rate limiter (libfranka's `limit_rate`; default true).
    interface_limit_rate: Option<bool>,
    /// The controller's own bound on each joint torque's rate (N m/s; default
    /// 1000, libfranka's kMaxTorqueRate; 0 turns it off).
    torque_rate_limit: Option<f64>,
    /// "velocity_error" (default: D acts on v_d - pdot) or "velocity" (the paper's -D pdot).
    damping_law: Option<String>,
    /// "force" (default) or "acceleration": what the QP's R weighs.
    input_metric: Option<String>,
    /// "force" (default: the QP adds a force) or "gains" (the 1-step QP
    /// varies the impedance gains, `controller::gain_variation`).
    modification: Option<String>,
    /// "nearest" (default) or "base_ray": where the barrier is linearised.
    linearisation: Option<String>,
    /// The barrier rows keep their n' pdot / gamma term (default true).
    barrier_velocity_term: Option<bool>,
    /// Each tick's QP is warm-started from the last tick's active set
    /// (default true; false solves every QP cold).
    warm_start: Option<bool>,
    /// Time constant of the MPC's model-error estimate (s; 0 turns it off).
    model_error_time_constant: Option<f64>,
    /// Time constant of a first-order filter on the measured joint
    /// velocities (s; default 0, unfiltered).
    velocity_filter: Option<f64>,
    /// Time constant of the joint-velocity guard (s; default
    /// `VELOCITY_GUARD_TIME_CONSTANT`; 0 turns it off).
    velocity_guard_time_constant: Option<f64>,
    /// The fraction of each joint's velocity limit where the guard starts
    /// (default `VELOCITY_GUARD_ONSET`).
    velocity_guard_onset: Option<f64>,
    /// Width of the zone before each end of a joint's range where the
    /// position guard acts (rad; default `POSITION_GUARD_ZONE`; 0 turns it off).
    position_guard_zone: Option<f64>,
    /// Natural frequency of the position guard's spring (rad/s; default
    /// `POSITION_GUARD_FREQUENCY`).
    position_guard_frequency: Option<f64>,
    /// The MPC's horizon N (stages; default the solver's, 10).
    horizon: Option<usize>,
    reference: ReferenceSpec,
    #[serde(default)]
    obstacles: Vec<ObstacleSpec>,
    push: Option<Push>,
    faults: Option<FaultSpec>,
    paper: Option<toml::Table>,
}

/// One scenario, checked.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The scenario's name (its file's stem).
    pub id: String,
    /// What it shows.
    pub description: String,
    /// Which plant: the Panda or the double integrator.
    pub robot: Robot,
    /// PVI or the 1-step baseline.
    pub controller: ControllerKind,
    /// Simulated time (s).
    pub duration: f64,
    /// Control period (s).
    pub control_period: f64,
    /// Prediction step Ts (s).
    pub prediction_step: f64,
    /// Barrier decay rate gamma.
    pub gamma: f64,
    /// Force predictor.
    pub predictor: Predictor,
    /// Translational stiffness (N/m).
    pub stiffness: f64,
    /// Translational damping (N s/m).
    pub damping: f64,
    /// Rotational stiffness (N m / rad).
    pub rotational_stiffness: f64,
    /// Standard deviation of the force sensor's noise (N).
    pub force_noise: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Which inertial parameters the plant uses.
    pub inertials: InertialSet,
    /// The plant's joint friction (`sim::friction`).
    pub plant_friction: Friction,
    /// Time constant of the plant's torque tracking (s; 0: exact).
    pub plant_torque_lag: f64,
    /// The robot interface clamps each joint torque's rate (`sim::interface`).
    pub interface_limit_rate: bool,
    /// The controller's own bound on each joint torque's rate (N m/s; 0: none).
    pub torque_rate_limit: f64,
    /// Bound on |F_mod| (N).
    pub f_mod_limit: f64,
    /// Margin added to D_s in the controller's rows (m, default
    /// [`PLANNING_MARGIN`](crate::controller::PLANNING_MARGIN)).
    pub planning_margin: f64,
    /// Damping on pdot (the paper's law) instead of on the velocity error.
    pub absolute_damping: bool,
    /// The QP weighs changes of Cartesian acceleration, not force.
    pub acceleration_metric: bool,
    /// The 1-step QP varies the impedance gains instead of adding a force.
    pub gain_variation: bool,
    /// Each tick's QP is warm-started from the last tick's active set.
    pub warm_start: bool,
    /// Time constant of the MPC's model-error estimate (s; 0: off).
    pub model_error_time_constant: f64,
    /// Where the barrier is linearised, and whether its rows keep the velocity term.
    pub barrier: BarrierForm,
    /// Time constant of the joint-velocity measurement's filter (s; 0: none).
    pub velocity_filter: f64,
    /// The joint-velocity guard's time constant (s; 0: off) and onset (a
    /// fraction of each joint's limit; `crate::joint_guard`).
    pub velocity_guard: (f64, f64),
    /// The position guard's zone (rad; 0: off) and frequency (rad/s).
    pub position_guard: (f64, f64),
    /// The MPC's horizon (stages); `None`: the solver's default (10).
    pub horizon: Option<usize>,
    /// The reference trajectory.
    pub reference: ReferenceSpec,
    /// The obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// The operator's push, if any.
    pub push: Option<Push>,
    /// Sensor faults.
    pub faults: FaultSpec,
    /// The paper's reported values, for the summary table.
    pub paper: toml::Table,
}

/// The horizons (stages) of the Panda PVI solvers generated for the
/// `horizon` key; 10 is the paper's.
pub const HORIZONS: [usize; 4] = [5, 10, 20, 40];

/// Built-in scenarios: (id, file text).
pub const BUILT_IN: [(&str, &str); 12] = [
    ("di2d", include_str!("../../scenarios/di2d.toml")),
    (
        "free-gamma-1",
        include_str!("../../scenarios/free-gamma-1.toml"),
    ),
    (
        "free-gamma-3",
        include_str!("../../scenarios/free-gamma-3.toml"),
    ),
    (
        "free-gamma-5",
        include_str!("../../scenarios/free-gamma-5.toml"),
    ),
    (
        "free-one-step-gamma-5",
        include_str!("../../scenarios/free-one-step-gamma-5.toml"),
    ),
    (
        "free-one-step-gains-gamma-5",
        include_str!("../../scenarios/free-one-step-gains-gamma-5.toml"),
    ),
    (
        "force-pred",
        include_str!("../../scenarios/force-pred.toml"),
    ),
    (
        "guidance-pvi",
        include_str!("../../scenarios/guidance-pvi.toml"),
    ),
    (
        "guidance-one-step",
        include_str!("../../scenarios/guidance-one-step.toml"),
    ),
    ("assembly", include_str!("../../scenarios/assembly.toml")),
    (
        "several-obstacles",
        include_str!("../../scenarios/several-obstacles.toml"),
    ),
    (
        "moving-obstacle",
        include_str!("../../scenarios/moving-obstacle.toml"),
    ),
];

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Neither a built-in id nor a readable file.
    #[error("{name}: not a built-in scenario ({known}) and not readable: {source}")]
    NotFound {
        /// The name asked for.
        name: String,
        /// The built-in ids, comma-separated.
        known: String,
        /// Why the file could not be read.
        source: std::io::Error,
    },
    /// Not TOML, or an unknown or mistyped key (the message has its line).
    #[error("{origin}: {message}")]
    Syntax {
        /// The scenario's id or path.
        origin: String,
        /// The TOML parser's message on one line.
        message: String,
    },
    /// A value outside what the simulator accepts; the message starts with its key.
    #[error("{origin}: {message}")]
    Invalid {
        /// The scenario's id or path.
        origin: String,
        /// `key: what is wrong`.
        message: String,
    },
}

impl Scenario {
    /// A built-in id or a path to a scenario file.
    pub fn load(name: &str) -> Result<Scenario, ScenarioError> {
        if let Some((_, text)) = BUILT_IN.iter().find(|(id, _)| *id == name) {
            return Scenario::parse(text, name);
        }
        let text = std::fs::read_to_string(name).map_err(|source| {
            let ids: Vec<&str> = BUILT_IN.iter().map(|(id, _)| *id).collect();
            ScenarioError::NotFound {
                name: name.to_owned(),
                known: ids.join(", "),
                source,
            }
        })?;
        Scenario::parse(&text, name)
    }

    /// Parses and checks a scenario's text; `origin` names it in messages.
    pub fn parse(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let f: File = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
            origin: origin.to_owned(),
            message: e.to_string().replace('\n', " ").trim().to_owned(),
        })?;
        let err = |message: String| ScenarioError::Invalid {
            origin: origin.to_owned(),
            message,
        };
        let robot = choice(
            "robot",
            Some(&f.robot),
            &[
                ("panda", Robot::Panda),
                ("double_integrator", Robot::DoubleIntegrator),
            ],
        )
        .map_err(err)?;
        let controller = choice(
            "controller",
            Some(&f.controller),
            &[
                ("pvi", ControllerKind::Pvi),
                ("one_step", ControllerKind::OneStep),
            ],
        )
        .map_err(err)?;
        let predictor = choice(
            "predictor",
            Some(&f.predictor),
            &[
                ("zero", Predictor::Zero),
                ("constant", Predictor::Constant),
                ("linear", Predictor::Linear),
                ("linear_reading", Predictor::LinearFromReading),
            ],
        )
        .map_err(err)?;
        let linearisation = choice(
            "linearisation",
            f.linearisation.as_deref().or(Some("nearest")),
            &[
                ("nearest", Linearisation::Nearest),
                ("base_ray", Linearisation::BaseRay),
            ],
        )
        .map_err(err)?;
        if f.horizon.is_some() && (robot, controller) != (Robot::Panda, ControllerKind::Pvi) {
            return Err(err(
                "horizon: only the Panda's PVI controller has solvers at other horizons".into(),
            ));
        }
        let rate_rows = f.torque_rate_limit.is_none_or(|v| v > 0.0);
        if f.horizon.is_some_and(|n| n != 10) && (f.obstacles.len() > 1 || !rate_rows) {
            return Err(err("horizon: other than 10 only with one obstacle and the torque-rate rows (torque_rate_limit > 0)".into()));
        }
        let dim = if robot == Robot::Panda { 3 } else { 2 };
        check_numbers(&f).map_err(err)?;
        check_geometry(&f, dim).map_err(err)?;
        let absolute_damping = choice(
            "damping_law",
            f.damping_law.as_deref().or(Some("velocity_error")),
            &[("velocity_error", false), ("velocity", true)],
        )
        .map_err(err)?;
        let acceleration_metric = choice(
            "input_metric",
            f.input_metric.as_deref().or(Some("force")),
            &[("force", false), ("acceleration", true)],
        )
        .map_err(err)?;
        let gain_variation = choice(
            "modification",
            f.modification.as_deref().or(Some("force")),
            &[("force", false), ("gains", true)],
        )
        .map_err(err)?;
        let one_step = (robot, controller) == (Robot::Panda, ControllerKind::OneStep);
        if gain_variation && (!one_step || acceleration_metric) {
            return Err(err("modification: \"gains\" only with the Panda's 1-step controller and the force metric".into()));
        }
        let plant_friction = plant_friction(f.plant_friction.as_ref()).map_err(err)?;
        let faults = f.faults.clone().unwrap_or_default();
        check_faults(&faults).map_err(err)?;
        let inertials = choice(
            "inertials",
            f.inertials.as_deref().or(Some("primary")),
            &[
                ("primary", InertialSet::Primary),
                ("alternative", InertialSet::Alternative),
            ],
        )
        .map_err(err)?;
        Ok(Scenario {
            id: f.id,
            description: f.description,
            robot,
            controller,
            duration: f.duration,
            control_period: f.control_period,
            prediction_step: f.prediction_step,
            gamma: f.gamma,
            predictor,
            stiffness: f.stiffness,
            damping: f.damping.unwrap_or(2.0 * f.stiffness.sqrt()),
            rotational_stiffness: f.rotational_stiffness.unwrap_or(10.0),
            force_noise: f.force_noise.unwrap_or(0.0),
            seed: f.seed.unwrap_or(1),
            inertials,
            plant_friction,
            plant_torque_lag: f.plant_torque_lag.unwrap_or(0.0),
            interface_limit_rate: f.interface_limit_rate.unwrap_or(true),
            torque_rate_limit: f
                .torque_rate_limit
                .unwrap_or(crate::sim::interface::MAX_TORQUE_RATE),
            f_mod_limit: f.f_mod_limit.unwrap_or(100.0),
            planning_margin: f
                .planning_margin
                .unwrap_or(crate::controller::PLANNING_MARGIN),
            absolute_damping,
            acceleration_metric,
            gain_variation,
            warm_start: f.warm_start.unwrap_or(true),
            model_error_time_constant: f
                .model_error_time_constant
                .unwrap_or(crate::controller::model_error::TIME_CONSTANT),
            barrier: BarrierForm {
                linearisation,
                velocity_term: f.barrier_velocity_term.unwrap_or(true),
            },
            velocity_filter: f.velocity_filter.unwrap_or(0.0),
            velocity_guard: (
                f.velocity_guard_time_constant
                    .unwrap_or(VELOCITY_GUARD_TIME_CONSTANT),
                f.velocity_guard_onset.unwrap_or(VELOCITY_GUARD_ONSET),
            ),
            position_guard: (
                f.position_guard_zone.unwrap_or(POSITION_GUARD_ZONE),
                f.position_guard_frequency
                    .unwrap_or(POSITION_GUARD_FREQUENCY),
            ),
            horizon: f.horizon,
            reference: f.reference,
            obstacles: f.obstacles,
            push: f.push,
            faults,
            paper: f.paper.unwrap_or_default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{Friction, Scenario, ScenarioError, BUILT_IN};

    fn with_friction(value: &str) -> Result<Scenario, ScenarioError> {
        let (_, text) = BUILT_IN
            .iter()
            .find(|(id, _)| *id == "free-gamma-5")
            .expect("built in");
        let text = text.replace(
            "robot = \"panda\"",
            &format!("robot = \"panda\"\nplant_friction = {value}"),
        );
        Scenario::parse(&text, "s.toml")
    }

    /// The keys of the campaign and the soak refuse a bad value by name, in one line.
    #[test]
    fn lags_and_periods_are_checked_by_key() {
        let (_, text) = BUILT_IN
            .iter()
            .find(|(id, _)| *id == "free-gamma-5")
            .expect("built in");
        let cases = [
            (
                "robot = \"panda\"",
                "robot = \"panda\"\nplant_torque_lag = -0.001",
                "plant_torque_lag:",
            ),
            (
                "robot = \"panda\"",
                "robot = \"panda\"\nplant_torque_lag = 2.0",
                "plant_torque_lag:",
            ),
            (
                "radius = 0.05",
                "radius = 0.05\nperiod = -1.0",
                "obstacles[0]:",
            ),
            (
                "[reference]",
                "[reference]\nperiod = -5.0",
                "reference.period:",
            ),
        ];
        for (from, to, key) in cases {
            let e = Scenario::parse(&text.replace(from, to), "s.toml")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("s.toml: {key}")), "{to}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        let push = text.replace(
            "[reference]",
            "[push]\nprofile = \"half_sine\"\namplitude = 5.0\ndirection = [0.0, 0.0, 1.0]\nstart = 1.0\nduration = 1.0\nperiod = -2.0\n\n[reference]",
        );
        let e = Scenario::parse(&push, "s.toml").unwrap_err().to_string();
        assert!(
            e.starts_with("s.toml: push:") && e.contains("period -2"),
            "{e}"
        );
        let ok = text.replace(
            "robot = \"panda\"",
            "robot = \"panda\"\nplant_torque_lag = 0.003",
        );
        assert_eq!(
            Scenario::parse(&ok, "s.toml").unwrap().plant_torque_lag,
            0.003
        );
    }

    #[test]
    fn plant_friction_takes_a_flag_or_a_model_name() {
        for (value, friction) in [
            ("false", Friction::None),
            ("true", Friction::Smooth),
            ("\"none\"", Friction::None),
            ("\"smooth\"", Friction::Smooth),
            ("\"sticking\"", Friction::Sticking),
        ] {
            assert_eq!(
                with_friction(value).unwrap().plant_friction,
                friction,
                "{value}"
            );
        }
        for bad in ["\"sticky\"", "1"] {
            let e = with_friction(bad).unwrap_err();
            assert!(matches!(e, ScenarioError::Invalid { .. }), "{e:?}");
            let e = e.to_string();
            assert!(e.starts_with("s.toml: plant_friction: expected"), "{e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }
}
