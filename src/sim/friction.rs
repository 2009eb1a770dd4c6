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
//!
//! That model is smooth: near rest it acts as a steep viscous term and never
//! holds a joint still. [`Friction::Sticking`] is its non-smooth limit
//! (phi2 -> infinity): Coulomb friction at the sigmoid's two saturation
//! levels, c+_i = phi1_i (1 - s_i) against positive and c-_i = phi1_i s_i
//! against negative motion, s_i = 1 / (1 + exp(-phi2_i phi3_i)), and a joint
//! at rest stays at rest while the torque on it is within [-c-_i, c+_i]
//! (stiction at the Coulomb level: the identification gives no separate
//! breakaway torque). It is time-stepped as an impulse (Moreau): over a
//! step dt the velocity v* of the frictionless step becomes
//!
//! ```text
//! v+ = argmin_v 1/2 (v - v*)' M (v - v*) + dt sum_i (c+_i max(v_i, 0) + c-_i max(-v_i, 0))
//! ```
//!
//! whose optimality conditions are M (v+ - v*) = -dt tau_f with tau_f,i in
//! the Coulomb set of v+_i: sliding joints lose c dt of momentum, and a joint
//! whose v+_i = 0 is held by a torque within its bounds.

use nalgebra::{Cholesky, SMatrix, SVector};

/// Which joint friction the plant has.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Friction {
    /// None (the ideal arm the controller assumes).
    #[default]
    None,
    /// The identified smooth model, [`joint_friction`].
    Smooth,
    /// Its non-smooth limit with sticking at rest, [`coulomb_step`].
    Sticking,
}

impl Friction {
    /// Every model, in the order of the docs.
    pub const ALL: [Friction; 3] = [Friction::None, Friction::Smooth, Friction::Sticking];

    /// `none`, `smooth` or `sticking`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The scenario's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Smooth => "smooth",
            Self::Sticking => "sticking",
        }
    }
}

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

/// The Coulomb levels of joint i: (against positive, against negative motion).
pub fn coulomb_levels(i: usize) -> (f64, f64) {
    let s = 1.0 / (1.0 + (-PHI2[i] * PHI3[i]).exp());
    (PHI1[i] * (1.0 - s), PHI1[i] * s)
}

/// Coordinate sweeps of [`coulomb_step`] at most; they stop once no velocity
/// moves by more than 1e-14 rad/s.
const SWEEPS: usize = 100;
/// Exact solves of [`coulomb_step`] on the joints' pattern at most.
const PIVOTS: usize = 8;

/// The velocity after one step of Coulomb friction with sticking: `v_free`
/// is the frictionless step's velocity, `m` the mass matrix (the minimisation
/// in the module's doc). Coordinate descent (exact in each joint, convergent
/// for a positive definite `m` but slow when it is ill-conditioned, as the
/// arm's is) finds which joints stick and which way the others slide; the
/// linear system of that pattern then gives the exact answer, and a pattern
/// it contradicts is corrected and solved again. Bounded: at most `SWEEPS`
/// sweeps and `PIVOTS` solves of N x N.
pub fn coulomb_step<const N: usize>(
    m: &SMatrix<f64, N, N>,
    v_free: &SVector<f64, N>,
    dt: f64,
) -> SVector<f64, N> {
    let mut v = *v_free;
    for _ in 0..SWEEPS {
        let mut moved = 0.0f64;
        for i in 0..N {
            // the coordinate's minimiser without friction, the others fixed
            let mut coupling = 0.0;
            for j in 0..N {
                if j != i {
                    coupling += m[(i, j)] * (v[j] - v_free[j]);
                }
            }
            let z = v_free[i] - coupling / m[(i, i)];
            let (c_pos, c_neg) = coulomb_levels(i);
            let (up, down) = (dt * c_pos / m[(i, i)], dt * c_neg / m[(i, i)]);
            let next = if z > up {
                z - up
            } else if z < -down {
                z + down
            } else {
                0.0
            };
            moved = moved.max((next - v[i]).abs());
            v[i] = next;
        }
        if moved <= 1e-14 {
            break;
        }
    }
    // the pattern: +1 / -1 sliding that way, 0 held
    let mut pattern: [i8; N] = core::array::from_fn(|i| (v[i] > 0.0) as i8 - (v[i] < 0.0) as i8);
    for _ in 0..PIVOTS {
        let Some(exact) = pattern_solve(m, v_free, dt, &pattern) else {
            break;
        };
        let tau = -(m * (exact - v_free)) / dt;
        let mut consistent = true;
        for i in 0..N {
            let (c_pos, c_neg) = coulomb_levels(i);
            let next = match pattern[i] {
                1 if exact[i] < 0.0 => 0,
                -1 if exact[i] > 0.0 => 0,
                0 if tau[i] > c_pos => 1,
                0 if tau[i] < -c_neg => -1,
                same => same,
            };
            consistent &= next == pattern[i];
            pattern[i] = next;
        }
        if consistent {
            return exact;
        }
    }
    v
}

/// The velocity that a sticking pattern gives: held joints at zero, sliding
/// ones losing their Coulomb level, M (v - v_free) = -dt tau_f on the sliding
/// rows. Held joints' rows and columns become the identity's, which keeps the
/// matrix positive definite (the sliding block of M, and ones); None if it is
/// not.
fn pattern_solve<const N: usize>(
    m: &SMatrix<f64, N, N>,
    v_free: &SVector<f64, N>,
    dt: f64,
    pattern: &[i8; N],
) -> Option<SVector<f64, N>> {
    let mut a = *m;
    let mut b = m * v_free;
    for i in 0..N {
        let (c_pos, c_neg) = coulomb_levels(i);
        match pattern[i] {
            0 => {
                for j in 0..N {
                    a[(i, j)] = 0.0;
                    a[(j, i)] = 0.0;
                }
                a[(i, i)] = 1.0;
                b[i] = 0.0;
            }
            1 => b[i] -= dt * c_pos,
            _ => b[i] += dt * c_neg,
        }
    }
    Some(Cholesky::new(a)?.solve(&b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd() -> SMatrix<f64, 3, 3> {
        SMatrix::<f64, 3, 3>::new(2.0, 0.3, 0.1, 0.3, 1.5, 0.2, 0.1, 0.2, 1.0)
    }

    #[test]
    fn coulomb_step_holds_at_rest_and_slows_sliding() {
        let (m, dt) = (spd(), 1e-3);
        // a push whose momentum per step is within the Coulomb levels: held
        // (holding it takes M v / dt = (0.175, -0.11, 0.04) N m)
        let weak = SVector::<f64, 3>::new(0.1 * dt, -0.1 * dt, 0.05 * dt);
        assert_eq!(coulomb_step(&m, &weak, dt), SVector::<f64, 3>::zeros());
        // sliding fast: every joint keeps its direction and loses speed
        let fast = SVector::<f64, 3>::new(0.5, -0.4, 0.3);
        let v = coulomb_step(&m, &fast, dt);
        for i in 0..3 {
            assert!(v[i] * fast[i] > 0.0 && v[i].abs() < fast[i].abs(), "{v}");
        }
        // optimality: tau_f = -M (v - v_free) / dt is the Coulomb level of each sliding joint
        let tau = -(m * (v - fast)) / dt;
        for i in 0..3 {
            let (c_pos, c_neg) = coulomb_levels(i);
            let level = if v[i] > 0.0 { c_pos } else { -c_neg };
            assert!(
                (tau[i] - level).abs() < 1e-9,
                "joint {i}: {} against {level}",
                tau[i]
            );
        }
        // friction never adds kinetic energy
        let energy = |v: &SVector<f64, 3>| 0.5 * (v.transpose() * m * v)[0];
        assert!(energy(&v) < energy(&fast));
    }

    #[test]
    fn coulomb_levels_are_the_smooth_models_saturation() {
        for i in 0..7 {
            let (c_pos, c_neg) = coulomb_levels(i);
            let fast = |v: f64| {
                let mut qd = SVector::<f64, 7>::zeros();
                qd[i] = v;
                joint_friction(&qd)[i]
            };
            assert!((fast(50.0) - c_pos).abs() < 1e-6 * c_pos, "joint {i}");
            assert!((fast(-50.0) + c_neg).abs() < 1e-6 * c_neg, "joint {i}");
        }
    }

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
