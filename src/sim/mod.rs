//! Simulation: the plant that stands in for the real robot, the paper's
//! scenarios, their metrics, logs and figures, and the timing of the
//! controller in them (repeated runs, and pacing on the control period).

pub mod error;
pub mod figures;
pub mod friction;
pub mod interface;
pub mod metrics;
pub mod pace;
pub mod plant;
pub mod report;
pub mod run;
pub mod scenario;
pub mod session;
pub mod soak;

pub use error::SimError;
pub use pace::Pace;
pub use plant::{Plant, PlantLimits, StepReport};
pub use run::{run, run_controlled, run_in_chunks, run_timed, RunResult, Sample};
pub use scenario::Scenario;
