//! Joint friction of the real Panda, for the plant only (the controller's
//! model has none): the smooth Coulomb-and-viscous model identified by
//! Gaz, Cognetti, Oliva, Robuffo Giordano and De Luca, "Dynamic
//! Identification of the Franka Emika Panda Robot With Retrieval of Feasible
//! Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4), 2019 (the
//! source of the link inertials in panda.toml):
//!
//! ```text
//! tau_f,i(qd_i) = phi1_i / (1 + exp(-phi2_i (qd_i + phi3_i))) - phi1_i / (1 + exp(-phi2_i phi3_i))
//! ```
//!
//! The torque the joint loses to friction; zero at rest by construction of
//! the offset term.

use nalgebra::SVector;

/// phi1 [N m], per joint 1..7.
const PHI1: [f64; 7] = [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489];
/// phi2 [s / rad].
const PHI2: [f64; 7] = [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336];
/// phi3 [rad / s].
const PHI3: [f64; 7] = [
    0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526,
];

/// The friction torque of the first N joints at joint velocity qd.
pub fn joint_friction<const N: usize>(qd: &SVector<f64, N>) -> SVector<f64, N> {
    SVector::from_fn(|i, _| {
        let sigmoid = |v: f64| PHI1[i] / (1.0 + (-PHI2[i] * v).exp());
        sigmoid(qd[i] + PHI3[i]) - sigmoid(PHI3[i])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_at_rest_and_opposes_motion() {
        assert!(joint_friction(&SVector::<f64, 6>::zeros()).norm() < 1e-15);
        for v in [-1.0, -0.01, 0.01, 1.0] {
            let f = joint_friction(&SVector::<f64, 6>::repeat(v));
            assert!(f.iter().all(|t| t * v > 0.0), "{f} at {v}");
        }
        // saturates near phi1 (1 - 1/(1 + exp(-phi2 phi3))) at high speed
        let f = joint_friction(&SVector::<f64, 6>::repeat(10.0));
        assert!((f[3] - 1.2794 * (1.0 - 1.0 / (1.0 + (-5.5903f64 * 0.036194).exp()))).abs() < 1e-9);
    }
}
