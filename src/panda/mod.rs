//! The Franka Emika Panda: parameters, kinematics, dynamics, operational
//! space (pvi-math.md section 1).

pub mod ik;
pub mod model;
pub mod observer;
pub mod operational;
pub mod orientation;
pub mod params;
pub mod spatial;

pub use model::{ModelState, Panda};
pub use observer::MomentumObserver;
pub use operational::{OperationalSpace, SingularityError};
pub use orientation::orientation_error;
pub use params::{InertialSet, PandaParams};
