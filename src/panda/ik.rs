//! Inverse kinematics by damped least squares, for placing the flange at a
//! scenario's start pose (not on the control path).

use super::model::Panda;
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3, Vector6};

/// Joint angles of the locked arm with the flange at `position` and
/// `rotation`, starting from `q0`. Err if it does not converge within limits.
pub fn solve_locked(
    model: &Panda<6>,
    position: &Vector3<f64>,
    rotation: &Matrix3<f64>,
    q0: &SVector<f64, 6>,
) -> Result<SVector<f64, 6>, String> {
    let mut q = *q0;
    for _ in 0..500 {
        let s = model.evaluate(&q, &SVector::zeros());
        let dp = position - s.position;
        let dr = Rotation3::from_matrix_unchecked(rotation * s.rotation.transpose()).scaled_axis();
        let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        if e.norm() < 1e-12 {
            break;
        }
        let j = s.jacobian;
        let damping = 1e-4;
        let jjt: SMatrix<f64, 6, 6> =
            j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * damping;
        let step = j.transpose() * jjt.cholesky().ok_or("IK: singular")?.solve(&e);
        q += step;
        for i in 0..6 {
            let joint = &model.params.joints[i];
            q[i] = q[i].clamp(joint.lower, joint.upper);
        }
    }
    let (p, r) = model.flange_pose(&q);
    let err =
        (p - position).norm() + Rotation3::from_matrix_unchecked(rotation * r.transpose()).angle();
    if err < 1e-6 {
        Ok(q)
    } else {
        Err(format!("IK did not reach {position:?} (error {err:.2e})"))
    }
}
