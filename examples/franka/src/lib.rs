//! The PVI controller on a real Franka Emika Panda: the 1 kHz torque
//! callback ([`callback`]), the dry run that replays a recorded state log
//! through it ([`replay`]), and, with `--features robot`, the libfranka-rs
//! connection (`robot`). Step by step: docs/franka.md.
#![warn(missing_docs)]

pub mod callback;
pub mod replay;
#[cfg(feature = "robot")]
pub mod robot;
