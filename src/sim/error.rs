//! Why a simulation could not run or its results could not be written.

use crate::controller::ConfigError;
use crate::panda::params::ParamsError;
use std::path::PathBuf;

/// A scenario that does not simulate, or a report that cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scenario's reference is not a trajectory.
    #[error("{scenario}: reference: {source}")]
    Reference {
        /// The scenario's id.
        scenario: String,
        /// What is wrong with it.
        source: ConfigError,
    },
    /// The controller refused its solver, obstacles or settings.
    #[error("{scenario}: {source}")]
    Controller {
        /// The scenario's id.
        scenario: String,
        /// What it refused.
        source: ConfigError,
    },
    /// No joint configuration puts the flange on the first waypoint.
    #[error("{scenario}: start pose: {source}")]
    StartPose {
        /// The scenario's id.
        scenario: String,
        /// Why the inverse kinematics gave up.
        source: crate::panda::ik::IkError,
    },
    /// The plant's parameters did not load.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The plant's integration failed (a non-finite state).
    #[error("{scenario}: the plant diverged at t = {t:.3} s")]
    Diverged {
        /// The scenario's id.
        scenario: String,
        /// When (s).
        t: f64,
    },
    /// The plant's zero-order hold could not be computed.
    #[error("{scenario}: discretisation failed")]
    Discretisation {
        /// The scenario's id.
        scenario: String,
    },
    /// A timing run did not repeat the first run's motion.
    #[error("{scenario}: timing run {run} left the first run's path at t = {t:.3} s (the simulation should be deterministic)")]
    NotDeterministic {
        /// The scenario's id.
        scenario: String,
        /// Which run (2, 3, ...).
        run: usize,
        /// When it left (s).
        t: f64,
    },
    /// A report file could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// metrics.json could not be serialised.
    #[error("metrics: {0}")]
    Json(#[from] serde_json::Error),
}
