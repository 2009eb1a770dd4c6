//! The momentum observer (De Luca and Mattone, ICRA 2003; Haddadin, De Luca
//! and Albu-Schaeffer, IEEE T-RO 2017, section IV): the external joint torque
//! from the model and the joint state alone, with no force sensor. With
//! M qdd + C qd + g = tau + tau_ext and dM/dt = C + C', the generalised
//! momentum p = M qd obeys dp/dt = tau + C' qd - g + tau_ext, so
//!
//! ```text
//! r(t) = K_O ( p(t) - p(0) - integral_0^t (tau + C' qd - g + r) ds )
//! ```
//!
//! tends to tau_ext with the first-order lag 1/K_O. The flange wrench
//! follows from tau_ext = J' w (six joints): w = J^-T tau_ext.
//!
//! The controller uses it when the force sensor is stale.

use super::model::ModelState;
use nalgebra::{SVector, Vector3};

/// Residual r of the momentum observer for the 6-joint (locked) arm.
#[derive(Clone, Copy, Debug)]
pub struct MomentumObserver {
    /// K_O (1/s).
    pub gain: f64,
    p0: SVector<f64, 6>,
    integral: SVector<f64, 6>,
    /// C' qd - g at the previous update (held over the period, like tau).
    beta: SVector<f64, 6>,
    residual: SVector<f64, 6>,
    started: bool,
}

impl MomentumObserver {
    /// An observer with the given gain (1/s): larger is faster and noisier.
    pub fn new(gain: f64) -> Self {
        MomentumObserver {
            gain,
            p0: SVector::zeros(),
            integral: SVector::zeros(),
            beta: SVector::zeros(),
            residual: SVector::zeros(),
            started: false,
        }
    }

    /// One update at the state `s` (evaluated at qd), after `tau` was applied
    /// for `dt` seconds since the previous update. Returns r (~ tau_ext).
    /// A non-finite input restarts the observer instead of poisoning it.
    pub fn update(
        &mut self,
        s: &ModelState<6>,
        qd: &SVector<f64, 6>,
        tau: &SVector<f64, 6>,
        dt: f64,
    ) -> SVector<f64, 6> {
        let p = s.mass_matrix * qd;
        let beta = s.coriolis_matrix.transpose() * qd - s.gravity;
        let finite = p
            .iter()
            .chain(beta.iter())
            .chain(tau.iter())
            .all(|v| v.is_finite());
        if !(finite && dt.is_finite() && dt >= 0.0) {
            self.started = false;
            self.residual = SVector::zeros();
            return self.residual;
        }
        if !self.started {
            self.p0 = p;
            self.integral = SVector::zeros();
            self.residual = SVector::zeros();
            self.started = true;
        } else {
            self.integral += (tau + self.beta + self.residual) * dt;
            self.residual = (p - self.p0 - self.integral) * self.gain;
        }
        self.beta = beta;
        self.residual
    }

    /// The estimated external force at the flange, [J^-T r]_{0..3}; None when
    /// J is (numerically) singular.
    pub fn flange_force(&self, s: &ModelState<6>) -> Option<Vector3<f64>> {
        let w = s.jacobian.transpose().lu().solve(&self.residual)?;
        w.iter()
            .all(|v| v.is_finite())
            .then(|| Vector3::new(w[0], w[1], w[2]))
    }
}
