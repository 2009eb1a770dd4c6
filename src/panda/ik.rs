//! Inverse kinematics by damped least squares, for placing the flange at a
//! scenario's start pose (not on the control path).

use super::model::Panda;
use super::orientation::orientation_error;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

/// Why the inverse kinematics gave up.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// J J' + damping was not positive definite (a non-finite pose).
    #[error("IK: singular")]
    Singular,
    /// The pose was not reached within the joint limits.
    #[error("IK did not reach [{:.4}, {:.4}, {:.4}] (error {error:.2e})", target[0], target[1], target[2])]
    NotReached {
        /// The flange position asked for (m).
        target: [f64; 3],
        /// Position error plus orientation error (m + rad) where it stopped.
        error: f64,
    },
}

/// Joint angles of the locked arm with the flange at `position` and
/// `rotation`, starting from `q0`. Err if it does not converge within limits.
pub fn solve_locked(
    model: &Panda<6>,
    position: &Vector3<f64>,
    rotation: &Matrix3<f64>,
    q0: &SVector<f64, 6>,
) -> Result<SVector<f64, 6>, IkError> {
    let mut q = *q0;
    for _ in 0..500 {
        let s = model.evaluate(&q, &SVector::zeros());
        let dp = position - s.position;
        let dr = orientation_error(rotation, &s.rotation);
        let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        if e.norm() < 1e-12 {
            break;
        }
        let j = s.jacobian;
        let damping = 1e-4;
        let jjt: SMatrix<f64, 6, 6> =
            j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * damping;
        let step = j.transpose() * jjt.cholesky().ok_or(IkError::Singular)?.solve(&e);
        q += step;
        for i in 0..6 {
            let joint = &model.params.joints[i];
            q[i] = q[i].clamp(joint.lower, joint.upper);
        }
    }
    let (p, r) = model.flange_pose(&q);
    let err = (p - position).norm() + orientation_error(rotation, &r).norm();
    if err < 1e-6 {
        Ok(q)
    } else {
        Err(IkError::NotReached {
            target: [position.x, position.y, position.z],
            error: err,
        })
    }
}
