//! The joint guard: torques that keep each joint within the velocity limit
//! and the position range at which libfranka stops the robot, added only
//! where a joint comes near them.
//!
//! The controller commands the flange, and the locked arm has no redundancy:
//! near a singularity of J (J v = s u, s small) a flange velocity c along u
//! needs joint velocity c / s along v. At q2 near 0, where the axes of
//! joints 1 and 3 line up, that turns joints 1 and 3 against each other
//! beyond their velocity limits while the flange moves slowly; holding the
//! flange's orientation along a long path winds joint 3 beyond its range.
//! Neither limit is in the MPC's Cartesian model, so the guard keeps them
//! in joint space, each joint as if it were alone (1 / (M^-1)_ii is the
//! joint's inertia with the other joints free, so that every gain is scaled
//! to what the torque moves):
//!
//! - **Velocity.** Beyond `onset` times a joint's limit the excess decays
//!   with `time_constant` T:
//!   `tau_i = -(qd_i - clamp(qd_i, -a qd_max_i, a qd_max_i)) / ((M^-1)_ii T)`.
//! - **Position.** Within `zone` of a range's end a critically damped
//!   spring of natural frequency w pushes back:
//!   `tau_i = -(k_i e_i + 2 sqrt(k_i / (M^-1)_ii) qd_i)`, e_i the depth
//!   into the zone (positive at the upper end, negative at the lower) and
//!   k_i = w^2 / (M^-1)_ii, raised to `min_stiffness` for a light joint
//!   (a wrist's spring at w alone gives way to the rotational impedance's
//!   steady pull) but never past a natural frequency of 2 w. The damping
//!   acts both ways: a spring damped on the approach only launches a joint
//!   that starts deep in its zone out of it at w e.
//!
//! With every joint engaged the rates of M^-1 K are at most 6 times a lone
//! joint's (the Jacobi-scaled M^-1 has unit diagonal and trace 6): at the
//! defaults 6 dt / T = 0.6 and, at the highest natural frequency 2 w,
//! 6 * 4 w dt = 0.48 for a 1 ms tick, inside the explicit step's bound of
//! 2. Along a singular direction u a joint damping d acts on the flange as
//! a Cartesian damping of about d / s^2 (docs/campaign.md, item 10): the
//! price of staying within the joints' limits near a singularity, paid
//! only there.

use nalgebra::{Cholesky, SMatrix, SVector};

/// Joint-space torques near the joints' velocity limits and position ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointGuard {
    /// The fraction of each joint's velocity limit where the velocity part
    /// starts (0 to 1).
    pub onset: f64,
    /// Time constant (s) of the velocity excess's decay; 0 turns the
    /// velocity part off.
    pub time_constant: f64,
    /// Width (rad) of the zone before each end of a joint's range where the
    /// position part acts; 0 turns it off.
    pub zone: f64,
    /// Natural frequency (rad/s) of the position part's spring, for the
    /// joint's inertia.
    pub frequency: f64,
    /// The least stiffness (N m/rad) of the position part's spring: a light
    /// joint's spring at `frequency` alone would give way to a steady pull
    /// (the rotational impedance's on the wrist).
    pub min_stiffness: f64,
    /// Each joint's velocity limit (rad/s).
    pub velocity_limits: [f64; 6],
    /// Each joint's position range (rad).
    pub ranges: [(f64, f64); 6],
}

/// `JointGuard::onset` by default: half of each velocity limit.
pub const VELOCITY_GUARD_ONSET: f64 = 0.5;

/// `JointGuard::time_constant` by default (s).
pub const VELOCITY_GUARD_TIME_CONSTANT: f64 = 0.01;

/// `JointGuard::zone` by default (rad).
pub const POSITION_GUARD_ZONE: f64 = 0.2;

/// `JointGuard::frequency` by default (rad/s).
pub const POSITION_GUARD_FREQUENCY: f64 = 20.0;

/// `JointGuard::min_stiffness` by default (N m/rad).
pub const POSITION_GUARD_MIN_STIFFNESS: f64 = 20.0;

/// What the guard added in one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardTorque {
    /// The joint torques (N m).
    pub tau: SVector<f64, 6>,
    /// Some joint was beyond its velocity onset.
    pub velocity: bool,
    /// Some joint was inside a position zone.
    pub position: bool,
}

impl JointGuard {
    /// The guard with the default settings for joints with these velocity
    /// limits and position ranges.
    pub fn new(velocity_limits: [f64; 6], ranges: [(f64, f64); 6]) -> Self {
        JointGuard {
            onset: VELOCITY_GUARD_ONSET,
            time_constant: VELOCITY_GUARD_TIME_CONSTANT,
            zone: POSITION_GUARD_ZONE,
            frequency: POSITION_GUARD_FREQUENCY,
            min_stiffness: POSITION_GUARD_MIN_STIFFNESS,
            velocity_limits,
            ranges,
        }
    }

    /// The velocity part's acceleration demand per joint (rad/s^2, before
    /// the inertia): -excess / T, zero below the onset or when it is off.
    fn velocity_demand(&self, qd: &SVector<f64, 6>) -> SVector<f64, 6> {
        if self.time_constant.is_nan() || self.time_constant <= 0.0 {
            return SVector::zeros();
        }
        SVector::from_fn(|i, _| {
            let bound = self.onset * self.velocity_limits[i];
            -(qd[i] - qd[i].clamp(-bound, bound)) / self.time_constant
        })
    }

    /// Each joint's depth into a position zone (rad): positive at the upper
    /// end, negative at the lower, zero outside both or when the part is off.
    fn depths(&self, q: &SVector<f64, 6>) -> SVector<f64, 6> {
        if self.zone.is_nan() || self.zone <= 0.0 {
            return SVector::zeros();
        }
        SVector::from_fn(|i, _| {
            let (lower, upper) = self.ranges[i];
            (q[i] - (upper - self.zone)).max(0.0) + (q[i] - (lower + self.zone)).min(0.0)
        })
    }

    /// The position part's torque on a joint at `depth` into its zone with
    /// velocity `qd` and (M^-1)_ii `compliance`: a spring of stiffness
    /// max(w^2 / compliance, `min_stiffness`), its natural frequency held
    /// at most 2 w, critically damped for the joint's inertia.
    fn position_torque(&self, depth: f64, qd: f64, compliance: f64) -> f64 {
        if depth == 0.0 {
            return 0.0;
        }
        let w = self.frequency;
        let stiffness = (w * w / compliance)
            .max(self.min_stiffness)
            .min(4.0 * w * w / compliance);
        let damping = 2.0 * (stiffness / compliance).sqrt();
        -(stiffness * depth + damping * qd)
    }

    /// The guard's torque at joint state (q, qd) with mass matrix `mass`, or
    /// `None` when no joint is near a limit (or the guard is off, or a value
    /// is not finite, or `mass` is not positive definite).
    pub fn torque(
        &self,
        mass: &SMatrix<f64, 6, 6>,
        q: &SVector<f64, 6>,
        qd: &SVector<f64, 6>,
    ) -> Option<GuardTorque> {
        let demand = self.velocity_demand(qd);
        let depth = self.depths(q);
        let velocity = demand.iter().any(|a| *a != 0.0);
        let position = depth.iter().any(|d| *d != 0.0);
        // a non-finite state or mass gives no torque (f64::max would hide a NaN q)
        let finite = q
            .iter()
            .chain(qd.iter())
            .chain(mass.iter())
            .all(|v| v.is_finite());
        if !(velocity || position) || !finite {
            return None;
        }
        let inverse = Cholesky::new(*mass)?.inverse();
        let tau = SVector::<f64, 6>::from_fn(|i, _| {
            let compliance = inverse[(i, i)];
            demand[i] / compliance + self.position_torque(depth[i], qd[i], compliance)
        });
        tau.iter().all(|t| t.is_finite()).then_some(GuardTorque {
            tau,
            velocity,
            position,
        })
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

    fn guard() -> JointGuard {
        JointGuard::new([2.0, 2.0, 2.0, 2.0, 3.0, 3.0], [(-2.0, 2.0); 6])
    }

    #[test]
    fn away_from_every_limit_the_guard_is_silent() {
        let qd = SVector::<f64, 6>::from_fn(|i, _| if i % 2 == 0 { 0.99 } else { -0.99 });
        let q = SVector::<f64, 6>::from_fn(|i, _| if i % 2 == 0 { 1.79 } else { -1.79 });
        assert_eq!(guard().torque(&mass(), &q, &qd), None);
        let off = JointGuard {
            time_constant: 0.0,
            zone: 0.0,
            ..guard()
        };
        let beyond = SVector::repeat(10.0);
        assert_eq!(off.torque(&mass(), &beyond, &beyond), None);
    }

    #[test]
    fn the_velocity_excess_of_a_lone_joint_decays_with_the_time_constant() {
        let g = guard();
        let m = mass();
        let mut qd = SVector::<f64, 6>::zeros();
        qd[4] = -2.5; // 1.0 beyond the onset of 1.5
        let t = g.torque(&m, &SVector::zeros(), &qd).unwrap();
        assert!(t.velocity && !t.position);
        for i in [0, 1, 2, 3, 5] {
            assert_eq!(t.tau[i], 0.0);
        }
        assert!(t.tau[4] > 0.0, "the torque opposes the velocity");
        // the joint's own acceleration: (M^-1 tau)_4 = -excess / T
        let acceleration = m.try_inverse().unwrap() * t.tau;
        assert!((acceleration[4] - 1.0 / g.time_constant).abs() < 1e-9);
    }

    #[test]
    fn inside_a_zone_a_critically_damped_spring_pushes_back() {
        let g = guard();
        let m = mass();
        let minv = m.try_inverse().unwrap();
        let c = minv[(2, 2)];
        // the stiffness the rule gives joint 2, and its damping
        let k = (g.frequency * g.frequency / c)
            .max(g.min_stiffness)
            .min(4.0 * g.frequency * g.frequency / c);
        let d = 2.0 * (k / c).sqrt();
        // joint 2 is 0.05 into its upper zone (zone starts at 1.8)
        let mut q = SVector::<f64, 6>::zeros();
        q[2] = 1.85;
        let mut qd = SVector::<f64, 6>::zeros();
        qd[2] = 0.3;
        let t = g.torque(&m, &q, &qd).unwrap();
        assert!(t.position && !t.velocity);
        for i in [0, 1, 3, 4, 5] {
            assert_eq!(t.tau[i], 0.0);
        }
        assert!((t.tau[2] + k * 0.05 + d * 0.3).abs() < 1e-9, "{}", t.tau[2]);
        // leaving the zone: damped too
        qd[2] = -0.3;
        let tau = g.torque(&m, &q, &qd).unwrap().tau[2];
        assert!((tau + k * 0.05 - d * 0.3).abs() < 1e-9, "{tau}");
        // the lower end pushes the other way
        q[2] = -1.9;
        qd[2] = 0.0;
        let tau = g.torque(&m, &q, &qd).unwrap().tau[2];
        assert!((tau - k * 0.1).abs() < 1e-9, "{tau}");
    }

    #[test]
    fn a_light_joint_gets_the_least_stiffness_and_a_heavy_one_its_frequency() {
        let g = guard();
        let w2 = g.frequency * g.frequency;
        // (M^-1)_ii: a light joint (w^2 c below the least stiffness), a
        // heavy one, and one so light that 2 w caps it
        let (light, heavy, lightest) = (w2 / 10.0, 0.5, 4.0 * w2 / g.min_stiffness * 2.0);
        let spring = |c: f64| -g.position_torque(0.1, 0.0, c) / 0.1;
        assert!((spring(light) - g.min_stiffness).abs() < 1e-9);
        assert!((spring(heavy) - w2 / heavy).abs() < 1e-9);
        assert!((spring(lightest) - 4.0 * w2 / lightest).abs() < 1e-9);
    }

    #[test]
    fn a_non_finite_state_or_mass_gives_no_torque() {
        let g = guard();
        let fast = SVector::<f64, 6>::repeat(3.0);
        let mut qd = fast;
        qd[2] = f64::NAN;
        assert_eq!(g.torque(&mass(), &SVector::zeros(), &qd), None);
        let mut q = SVector::<f64, 6>::zeros();
        q[1] = f64::INFINITY;
        assert_eq!(g.torque(&mass(), &q, &SVector::zeros()), None);
        // a NaN angle with a joint beyond its velocity onset
        q[1] = f64::NAN;
        assert_eq!(g.torque(&mass(), &q, &fast), None);
        let mut m = mass();
        m[(1, 1)] = f64::INFINITY;
        assert_eq!(g.torque(&m, &SVector::zeros(), &fast), None);
        assert_eq!(g.torque(&-mass(), &SVector::zeros(), &fast), None);
    }
}
