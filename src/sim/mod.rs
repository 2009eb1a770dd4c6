//! Simulation: the plant that stands in for the real robot.

pub mod plant;

pub use plant::{Plant, PlantLimits, StepReport};
