//! The robot's torque interface between the controller and the plant, as
//! libfranka's torque control loop treats a command (libfranka
//! `control_loop.cpp`, `rate_limiting.h`):
//!
//! - the command is the joint torque without gravity, which the robot adds
//!   itself (here: the controller's `tau` less its gravity term);
//! - with `limit_rate` (libfranka's `limit_rate = true`, the default here)
//!   each joint's command moves from the last one by at most
//!   `kMaxTorqueRate` (1000 N m/s) times the 1 ms period, as `limitRate`
//!   clamps it;
//! - the total torque is saturated at the joints' effort limits (the
//!   interface specification's recommended limits; the real robot aborts
//!   with a reflex instead, which the simulation would hide);
//! - the result is held for the period (the plant's zero-order hold).
//!
//! libfranka's optional low-pass filter (`cutoff_frequency`) is not
//! modelled: the controller's own output is what is studied.

use nalgebra::SVector;

pub use crate::robot::{FRANKA_MAX_TORQUE_RATE as MAX_TORQUE_RATE, FRANKA_PERIOD as PERIOD};

/// What the interface did to one command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied<const N: usize> {
    /// The joint torque the arm receives (gravity included), N m.
    pub tau: SVector<f64, N>,
    /// Some joint's change was clamped by the rate limiter.
    pub rate_limited: bool,
    /// Some joint's torque was saturated at its effort limit.
    pub saturated: bool,
}

/// The torque interface of an arm with N driven joints.
#[derive(Clone, Copy, Debug)]
pub struct TorqueInterface<const N: usize> {
    /// Clamp each joint's rate to `max_rate` (libfranka's `limit_rate`).
    pub limit_rate: bool,
    /// N m/s per joint.
    pub max_rate: f64,
    /// |tau_i| <= effort_i.
    pub effort: [f64; N],
    /// The last command after the limiter, without gravity (libfranka's
    /// `tau_J_d`); None before the first.
    last: Option<SVector<f64, N>>,
}

impl<const N: usize> TorqueInterface<N> {
    /// libfranka's defaults: the rate limiter on at 1000 N m/s.
    pub fn new(effort: [f64; N]) -> Self {
        TorqueInterface {
            limit_rate: true,
            max_rate: MAX_TORQUE_RATE,
            effort,
            last: None,
        }
    }

    /// One period: the controller's total torque `tau` and the gravity
    /// term it contains, to what the arm receives. The first command has
    /// no predecessor: libfranka's starts from the robot's zero command
    /// with gravity compensated, so its first change is `tau - gravity`.
    pub fn apply(&mut self, tau: &SVector<f64, N>, gravity: &SVector<f64, N>) -> Applied<N> {
        let mut command = tau - gravity;
        let mut rate_limited = false;
        if self.limit_rate {
            let last = self.last.unwrap_or_else(SVector::zeros);
            let step = self.max_rate * PERIOD;
            for i in 0..N {
                let change = command[i] - last[i];
                if change.abs() > step {
                    command[i] = last[i] + change.clamp(-step, step);
                    rate_limited = true;
                }
            }
        }
        self.last = Some(command);
        let mut applied = command + gravity;
        let mut saturated = false;
        for i in 0..N {
            if applied[i].abs() > self.effort[i] {
                applied[i] = applied[i].clamp(-self.effort[i], self.effort[i]);
                saturated = true;
            }
        }
        Applied {
            tau: applied,
            rate_limited,
            saturated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn the_limiter_clamps_each_joint_to_one_newton_metre_per_period() {
        let mut i = TorqueInterface::new([87.0, 12.0]);
        let g = Vector2::new(5.0, -1.0);
        let first = i.apply(&Vector2::new(5.5, -1.0), &g);
        assert_eq!(first.tau, Vector2::new(5.5, -1.0));
        assert!(!first.rate_limited);
        let jump = i.apply(&Vector2::new(9.0, -4.0), &g);
        assert!(jump.rate_limited);
        assert!((jump.tau - Vector2::new(6.5, -2.0)).abs().max() < 1e-12);
        // the next change is measured from the limited command
        let next = i.apply(&Vector2::new(7.0, -2.5), &g);
        assert!(!next.rate_limited);
        assert!((next.tau - Vector2::new(7.0, -2.5)).abs().max() < 1e-12);
    }

    #[test]
    fn off_it_passes_the_command_and_still_saturates() {
        let mut i = TorqueInterface::new([87.0, 12.0]);
        i.limit_rate = false;
        let zero = Vector2::zeros();
        i.apply(&zero, &zero);
        let out = i.apply(&Vector2::new(50.0, 20.0), &zero);
        assert!(!out.rate_limited && out.saturated);
        assert_eq!(out.tau, Vector2::new(50.0, 12.0));
    }
}
