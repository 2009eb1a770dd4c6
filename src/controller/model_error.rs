//! The force the MPC's model gets wrong, estimated from the measured motion
//! (a disturbance observer on the model the QP predicts with; offset-free
//! MPC, docs/faults.md).
//!
//! Each tick the controller knows the model's acceleration under the force
//! it applies (section 1 of pvi-math.md with a_d = 0):
//!
//! ```text
//! pdd_model = Lambda_inv (K dp + D dpd + F_mod + F_ext) + Xi dpd
//! ```
//!
//! At the next tick the measured velocity says what the acceleration was, and
//!
//! ```text
//! d_raw = Lambda ((pdot_k+1 - pdot_k) / dt - pdd_model,k)
//! ```
//!
//! is the force that, added to the model's input, explains the difference:
//! joint friction, a lag of the torque tracking, wrong inertials, the
//! rotational impedance's pull on the flange (the block [M_xi^-1]_tr of (8)
//! that the translational model leaves out), clipped torques. A first-order
//! filter gives d, which the QP takes as a known force held over its horizon,
//! like the predicted F_ext. The model's acceleration does not depend on d,
//! so d feeds no loop of its own.

use nalgebra::{SMatrix, SVector};

/// What the last tick's model predicted.
#[derive(Clone, Copy, Debug)]
struct Prediction<const D: usize> {
    t: f64,
    velocity: SVector<f64, D>,
    acceleration: SVector<f64, D>,
    lambda: SMatrix<f64, D, D>,
}

/// The estimate's default time constant (s): ten control periods, fast
/// enough to follow sticking friction and the rotational pull as the pose
/// changes, slow enough that velocity noise of 5 mrad/s moves d by about 1 N.
pub const TIME_CONSTANT: f64 = 0.01;

/// A gap between ticks longer than this (s) restarts the estimate's
/// difference quotient instead of reading a stale prediction.
const LONGEST_GAP: f64 = 0.05;

/// The low-passed model error d (N) of a D-axis Cartesian model.
#[derive(Clone, Copy, Debug)]
pub struct ModelError<const D: usize> {
    estimate: SVector<f64, D>,
    last: Option<Prediction<D>>,
}

impl<const D: usize> Default for ModelError<D> {
    fn default() -> Self {
        ModelError {
            estimate: SVector::zeros(),
            last: None,
        }
    }
}

impl<const D: usize> ModelError<D> {
    /// d, the force to add to the model's input (zero until two ticks have passed).
    pub fn estimate(&self) -> SVector<f64, D> {
        self.estimate
    }

    /// Compares the velocity measured at `t` with the last prediction and
    /// moves d towards the difference with time constant `time_constant`
    /// (s; 0 leaves d at zero).
    pub fn correct(&mut self, t: f64, velocity: &SVector<f64, D>, time_constant: f64) {
        let Some(last) = self.last.take() else {
            return;
        };
        let dt = t - last.t;
        if !(time_constant > 0.0 && dt > 0.0 && dt <= LONGEST_GAP) {
            return;
        }
        let raw = last.lambda * ((velocity - last.velocity) / dt - last.acceleration);
        if raw.iter().all(|v| v.is_finite()) {
            self.estimate += (raw - self.estimate) * (dt / (time_constant + dt));
        }
    }

    /// Records the model's acceleration at `t` under the applied force, for
    /// the next tick's comparison. A model without an inverse, or a
    /// non-finite one, records nothing.
    pub fn predict(
        &mut self,
        t: f64,
        velocity: &SVector<f64, D>,
        acceleration: &SVector<f64, D>,
        lambda_inv: &SMatrix<f64, D, D>,
    ) {
        self.last = lambda_inv
            .try_inverse()
            .filter(|l| l.iter().chain(acceleration.iter()).all(|v| v.is_finite()))
            .map(|lambda| Prediction {
                t,
                velocity: *velocity,
                acceleration: *acceleration,
                lambda,
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    /// A constant unmodelled force on a unit-free model is found, and a
    /// correct model leaves d at zero.
    #[test]
    fn a_constant_unmodelled_force_is_found() {
        let lambda_inv = Matrix2::new(0.5, 0.1, 0.1, 0.25);
        let hidden = Vector2::new(3.0, -1.5);
        let dt = 1e-3;
        for (force, expected) in [(hidden, hidden), (Vector2::zeros(), Vector2::zeros())] {
            let mut e = ModelError::<2>::default();
            let mut v = Vector2::zeros();
            for k in 0..2000 {
                let t = k as f64 * dt;
                e.correct(t, &v, 0.05);
                let modelled = Vector2::new(0.2, -0.4) * (t * 3.0).sin();
                let model_acceleration = lambda_inv * modelled;
                e.predict(t, &v, &model_acceleration, &lambda_inv);
                v += lambda_inv * (modelled + force) * dt;
            }
            assert!(
                (e.estimate() - expected).norm() < 1e-9,
                "{} against {expected}",
                e.estimate()
            );
        }
    }

    #[test]
    fn no_time_constant_no_estimate_and_a_gap_restarts() {
        let mut e = ModelError::<2>::default();
        let l = Matrix2::identity();
        e.predict(0.0, &Vector2::zeros(), &Vector2::zeros(), &l);
        e.correct(1e-3, &Vector2::new(1.0, 1.0), 0.0);
        assert_eq!(e.estimate(), Vector2::zeros());
        e.predict(1e-3, &Vector2::zeros(), &Vector2::zeros(), &l);
        e.correct(1.0, &Vector2::new(1.0, 1.0), 0.05);
        assert_eq!(e.estimate(), Vector2::zeros());
        e.predict(1.0, &Vector2::zeros(), &Vector2::zeros(), &l);
        e.correct(1.0 + 1e-3, &Vector2::new(f64::NAN, 0.0), 0.05);
        assert_eq!(e.estimate(), Vector2::zeros());
    }
}
