//! The real arm, through libfranka-rs (`--features robot`): connect, check
//! the start, and run the callback in libfranka's 1 kHz torque loop.
//! Untested on hardware here: nobody on the project has a robot.

use crate::callback::{ArmState, PviCallback};
use franka::{Finishable, Robot, RobotState, Torques, MAX_CUTOFF_FREQUENCY};
use pvi::qp::MpcQp;
use pvi::robot::PandaController;
use std::time::Duration;

/// The flange must start within this distance of the reference's first
/// waypoint (m): the controller would otherwise pull it there with the
/// full impedance at once.
const START_TOLERANCE: f64 = 0.01;

/// libfranka's estimate of the external wrench on the flange, base frame
/// (`O_F_ext_hat_K`); its sign convention must be checked on the arm before
/// a run with obstacles (docs/franka.md, step 4): `sign` is +1 or -1.
fn arm_state(state: &RobotState, t: f64, sign: f64) -> ArmState {
    let f = &state.O_F_ext_hat_K;
    ArmState {
        time: t,
        q: state.q,
        dq: state.dq,
        f_ext: [sign * f[0], sign * f[1], sign * f[2]],
    }
}

/// Connects to `address`, checks the start pose, and runs the controller
/// for `duration` seconds with libfranka's rate limiter `limit_rate`.
pub fn run<S: MpcQp>(
    address: &str,
    controller: PandaController<S>,
    duration: f64,
    limit_rate: bool,
    force_sign: f64,
) -> Result<(), String> {
    let mut robot = Robot::new(address, None, None).map_err(|e| e.to_string())?;
    let state = robot.read_once().map_err(|e| e.to_string())?;
    let mut callback = PviCallback::new(controller);
    let start = arm_state(&state, 0.0, force_sign);
    let q6 = nalgebra::SVector::<f64, 6>::from_fn(|i, _| start.q[i]);
    let (position, _) = callback.controller.model.flange_pose(&q6);
    let (wanted, _) = callback.controller.mpc.reference.at(0.0);
    let locked = callback.controller.model.locked_angle;
    if (start.q[6] - locked).abs() > 0.05 {
        return Err(format!(
            "joint 7 is at {:.3} rad; the controller's model locks it at {locked:.3} rad: move it there first",
            start.q[6]
        ));
    }
    let offset = (position - wanted).norm();
    if offset > START_TOLERANCE {
        return Err(format!(
            "the flange is {offset:.3} m from the reference's first waypoint (at most {START_TOLERANCE} m): move the arm there first"
        ));
    }
    let mut elapsed = 0.0;
    let result = robot.control_torques(
        |state: &RobotState, step: &Duration| -> Torques {
            elapsed += step.as_secs_f64();
            let command = callback.tick(&arm_state(state, elapsed, force_sign));
            let mut torques = Torques::new(command.tau);
            if command.stop || elapsed >= duration {
                torques.set_motion_finished(true);
            }
            torques
        },
        limit_rate,
        // no low-pass filter: the command is what the simulation studied
        MAX_CUTOFF_FREQUENCY,
    );
    result.map_err(|e| e.to_string())
}
