//! The orientation error of the rotational impedance: the rotation vector
//! (axis times angle, SO(3)'s logarithm) that turns the current flange
//! rotation into the target one.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// theta with exp(theta^) R = R_target (theta^ the cross-product matrix): the rotation vector of R_target R'.
///
/// Through the unit quaternion, whose angle is an atan2: a matrix's angle
/// acos((tr - 1) / 2) is NaN where rounding puts the trace of a rotation
/// near the identity above 3, which held the arm still for whole runs
/// (docs/campaign.md, item 8). Finite for finite rotations, 0 at the
/// identity, and the angle in [0, pi].
pub fn orientation_error(target: &Matrix3<f64>, current: &Matrix3<f64>) -> Vector3<f64> {
    let r = Rotation3::from_matrix_unchecked(target * current.transpose());
    UnitQuaternion::from_rotation_matrix(&r).scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rotations 1e-15 rad apart: nalgebra's matrix angle is
    /// NaN on some of them (the trace rounds above 3); the error is finite
    /// and at rounding level on all.
    #[test]
    fn equal_rotations_give_a_zero_error_where_the_matrix_angle_is_nan() {
        let mut nan_angles = 0;
        for i in 0..2000 {
            let axis = Vector3::new(
                (i as f64 * 0.37).sin(),
                (i as f64 * 0.91).cos(),
                0.3 + (i as f64 * 0.13).sin(),
            );
            let angle = 0.001 * i as f64;
            let current = *Rotation3::from_scaled_axis(axis.normalize() * angle).matrix();
            // the same rotation, recomputed: a turn of 1e-15 rad
            let turn = Vector3::new(axis.z, -axis.x, axis.y).normalize() * 1e-15;
            let target = Rotation3::from_scaled_axis(turn).matrix() * current;
            let m = Rotation3::from_matrix_unchecked(target * current.transpose());
            if m.scaled_axis().iter().any(|v| v.is_nan()) {
                nan_angles += 1;
            }
            let e = orientation_error(&target, &current);
            assert!(e.norm() < 1e-14, "case {i}: {e}");
            assert!(e.iter().all(|v| v.is_finite()));
        }
        assert!(nan_angles > 0, "the case this guards against did not occur");
    }

    /// Away from the identity it is the rotation vector, up to pi.
    #[test]
    fn the_error_is_the_rotation_vector_of_the_relative_rotation() {
        let current = *Rotation3::from_euler_angles(0.3, -0.7, 1.1).matrix();
        for theta in [
            Vector3::new(1e-9, 0.0, 0.0),
            Vector3::new(0.0, -2e-5, 1e-5),
            Vector3::new(0.4, 0.2, -0.1),
            Vector3::new(0.0, 0.0, 3.0),
        ] {
            let target = Rotation3::from_scaled_axis(theta).matrix() * current;
            let e = orientation_error(&target, &current);
            assert!(
                (e - theta).norm() < 1e-12 * (1.0 + theta.norm()),
                "{theta}: {e}"
            );
        }
    }
}
