//! The joint-velocity guard: a joint damping that acts only on the part of
//! a joint's velocity beyond a fraction of its limit.
//!
//! The controller commands the flange, and the locked arm has no redundancy:
//! near a singularity of J (J v = s u, s small) a flange velocity c along u
//! needs joint velocity c / s along v. At q2 near 0, where the axes of
//! joints 1 and 3 line up, that turns joints 1 and 3 against each other
//! beyond their limits while the flange moves slowly, and libfranka stops
//! the robot there. Below `onset` times a joint's limit the guard is zero,
//! so the controller's nominal behaviour is untouched; beyond it each
//! joint's excess decays with `time_constant` as if the joint were alone:
//!
//! ```text
//! tau_i = -(qd_i - clamp(qd_i, -a qd_max_i, a qd_max_i)) / ((M^-1)_ii T)
//! ```
//!
//! 1 / (M^-1)_ii is the joint's inertia with the other joints free, so the
//! gain is scaled to what the torque moves; with every joint in excess the
//! rates of M^-1 K are at most 6 / T, so that 6 dt / T = 0.6 at the default
//! T = 10 ms and a 1 ms tick, inside the explicit step's bound of 2. Along
//! u the guard is a Cartesian damping of about d / s^2 (docs/campaign.md,
//! item 10): the price of staying within the joints' limits near a
//! singularity, paid only there.

use nalgebra::{Cholesky, SMatrix, SVector};

/// Joint damping beyond a fraction of each joint's velocity limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityGuard {
    /// The fraction of each joint's limit where the guard starts (0 to 1).
    pub onset: f64,
    /// Time constant (s) of the excess's decay; 0 turns the guard off.
    pub time_constant: f64,
    /// Each joint's velocity limit (rad/s).
    pub limits: [f64; 6],
}

/// `VelocityGuard::onset` by default: half of each limit.
pub const VELOCITY_GUARD_ONSET: f64 = 0.5;

/// `VelocityGuard::time_constant` by default (s).
pub const VELOCITY_GUARD_TIME_CONSTANT: f64 = 0.01;

impl VelocityGuard {
    /// The guard with the default onset and time constant for joints whose
    /// velocity limits are `limits`.
    pub fn new(limits: [f64; 6]) -> Self {
        VelocityGuard {
            onset: VELOCITY_GUARD_ONSET,
            time_constant: VELOCITY_GUARD_TIME_CONSTANT,
            limits,
        }
    }

    /// The guard's torque at joint velocity `qd` with mass matrix `mass`, or
    /// `None` when no joint is beyond its onset (or the guard is off, or
    /// `mass` is not positive definite and finite).
    pub fn torque(
        &self,
        mass: &SMatrix<f64, 6, 6>,
        qd: &SVector<f64, 6>,
    ) -> Option<SVector<f64, 6>> {
        if self.time_constant.is_nan() || self.time_constant <= 0.0 {
            return None;
        }
        let excess = SVector::<f64, 6>::from_fn(|i, _| {
            let bound = self.onset * self.limits[i];
            qd[i] - qd[i].clamp(-bound, bound)
        });
        // a NaN velocity gives a NaN excess, which this test also refuses
        if !excess.iter().any(|e| *e != 0.0) || !excess.iter().all(|e| e.is_finite()) {
            return None;
        }
        if !mass.iter().all(|m| m.is_finite()) {
            return None;
        }
        let inverse = Cholesky::new(*mass)?.inverse();
        let tau =
            SVector::<f64, 6>::from_fn(|i, _| -excess[i] / (inverse[(i, i)] * self.time_constant));
        tau.iter().all(|t| t.is_finite()).then_some(tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;

    fn mass() -> Matrix6<f64> {
        let a = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 * 0.1);
        a * a.transpose() + Matrix6::identity() * 0.5
    }

    #[test]
    fn below_the_onset_the_guard_is_silent() {
        let guard = VelocityGuard::new([2.0; 6]);
        let qd = SVector::<f64, 6>::from_fn(|i, _| if i % 2 == 0 { 0.99 } else { -0.99 });
        assert_eq!(guard.torque(&mass(), &qd), None);
        let off = VelocityGuard {
            time_constant: 0.0,
            ..guard
        };
        assert_eq!(off.torque(&mass(), &SVector::repeat(10.0)), None);
    }

    #[test]
    fn the_excess_of_a_lone_joint_decays_with_the_time_constant() {
        let guard = VelocityGuard::new([2.0, 2.0, 2.0, 2.0, 3.0, 3.0]);
        let m = mass();
        let mut qd = SVector::<f64, 6>::zeros();
        qd[4] = -2.5; // 1.0 beyond the onset of 1.5
        let tau = guard.torque(&m, &qd).unwrap();
        for i in [0, 1, 2, 3, 5] {
            assert_eq!(tau[i], 0.0);
        }
        assert!(tau[4] > 0.0, "the torque opposes the velocity");
        // the joint's own acceleration: (M^-1 tau)_4 = -excess / T
        let acceleration = m.try_inverse().unwrap() * tau;
        assert!((acceleration[4] - 1.0 / guard.time_constant).abs() < 1e-9);
    }

    #[test]
    fn a_non_finite_velocity_or_mass_gives_no_torque() {
        let guard = VelocityGuard::new([2.0; 6]);
        let mut qd = SVector::<f64, 6>::repeat(3.0);
        qd[2] = f64::NAN;
        assert_eq!(guard.torque(&mass(), &qd), None);
        let mut m = mass();
        m[(1, 1)] = f64::INFINITY;
        assert_eq!(guard.torque(&m, &SVector::repeat(3.0)), None);
        assert_eq!(guard.torque(&-mass(), &SVector::repeat(3.0)), None);
    }
}
