//! The translational impedance model the MPC predicts with (pvi-math.md
//! section 1, paper (8)-(11)) and its zero-order-hold discretisation
//! (paper (41)-(42)).
//!
//! ```text
//! x = [dp; dpd],  dp = p_d - p,  dpd = v_d - pdot,  u: force on the impedance model
//! A = [ 0               I               ]      B = [ 0           ]
//!     [ -Lambda_inv K   -(Lambda_inv D + Xi) ]      [ -Lambda_inv ]
//! Phi = expm(A Ts),  Gamma = int_0^Ts expm(A s) ds B
//! ```
//!
//! Everything is fixed-size: the discretisation allocates nothing.

use nalgebra::{SMatrix, SVector};

/// Cartesian stiffness and damping per axis (D = 2 sqrt(K) by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<const D: usize> {
    /// K, per axis (N/m).
    pub stiffness: SVector<f64, D>,
    /// D, per axis (N s/m).
    pub damping: SVector<f64, D>,
}

impl<const D: usize> Gains<D> {
    /// K = k I, D = 2 sqrt(k) I (critical damping for unit inertia).
    pub fn critically_damped(k: f64) -> Self {
        Gains {
            stiffness: SVector::repeat(k),
            damping: SVector::repeat(2.0 * k.sqrt()),
        }
    }
}

/// A and B of the continuous model for D Cartesian axes (NX = 2D, NU = D).
pub fn continuous_model<const D: usize, const NX: usize>(
    lambda_inv: &SMatrix<f64, D, D>,
    xi: &SMatrix<f64, D, D>,
    gains: &Gains<D>,
) -> (SMatrix<f64, NX, NX>, SMatrix<f64, NX, D>) {
    assert!(NX == 2 * D, "NX must be 2 D");
    let mut a = SMatrix::<f64, NX, NX>::zeros();
    let mut b = SMatrix::<f64, NX, D>::zeros();
    for i in 0..D {
        a[(i, D + i)] = 1.0;
        for j in 0..D {
            a[(D + i, j)] = -lambda_inv[(i, j)] * gains.stiffness[j];
            a[(D + i, D + j)] = -(lambda_inv[(i, j)] * gains.damping[j] + xi[(i, j)]);
            b[(D + i, j)] = -lambda_inv[(i, j)];
        }
    }
    (a, b)
}

/// expm(M) by scaling and squaring with the (6, 6) Padé approximant,
/// ||M / 2^s||_1 <= 1/2 (error below 1e-15 relative). `None` if M is not finite.
pub fn expm<const K: usize>(m: &SMatrix<f64, K, K>) -> Option<SMatrix<f64, K, K>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let norm = (0..K).map(|j| m.column(j).abs().sum()).fold(0.0, f64::max);
    let mut s = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 && s < 60 {
        scale *= 0.5;
        s += 1;
    }
    let a = m * scale;
    let a2 = a * a;
    let a4 = a2 * a2;
    let a6 = a4 * a2;
    // Padé (6, 6) coefficients c_k = (12 - k)! 6! / (12! k! (6 - k)!)
    const C: [f64; 7] = [
        1.0,
        0.5,
        5.0 / 44.0,
        1.0 / 66.0,
        1.0 / 792.0,
        1.0 / 15840.0,
        1.0 / 665280.0,
    ];
    let id = SMatrix::<f64, K, K>::identity();
    let even = id * C[0] + a2 * C[2] + a4 * C[4] + a6 * C[6];
    let odd = a * (id * C[1] + a2 * C[3] + a4 * C[5]);
    let num = even + odd;
    let den = even - odd;
    let mut e = solve_square(den, num)?;
    for _ in 0..s {
        e = e * e;
    }
    e.iter().all(|v| v.is_finite()).then_some(e)
}

/// X = A^-1 B by Gaussian elimination with partial pivoting (`None` if singular).
fn solve_square<const K: usize>(
    mut a: SMatrix<f64, K, K>,
    mut b: SMatrix<f64, K, K>,
) -> Option<SMatrix<f64, K, K>> {
    for c in 0..K {
        let pivot = (c..K).max_by(|&i, &j| a[(i, c)].abs().total_cmp(&a[(j, c)].abs()))?;
        if a[(pivot, c)] == 0.0 || a[(pivot, c)].is_nan() {
            return None;
        }
        a.swap_rows(c, pivot);
        b.swap_rows(c, pivot);
        for r in c + 1..K {
            let f = a[(r, c)] / a[(c, c)];
            if f != 0.0 {
                for k in c..K {
                    a[(r, k)] -= f * a[(c, k)];
                }
                for k in 0..K {
                    b[(r, k)] -= f * b[(c, k)];
                }
            }
        }
    }
    for c in (0..K).rev() {
        for k in 0..K {
            let mut v = b[(c, k)];
            for j in c + 1..K {
                v -= a[(c, j)] * b[(j, k)];
            }
            b[(c, k)] = v / a[(c, c)];
        }
    }
    Some(b)
}

/// Zero-order hold: (Phi, Gamma) from one exponential of [[A, B], [0, 0]] Ts.
/// `K` must be NX + NU.
pub fn discretise<const NX: usize, const NU: usize, const K: usize>(
    a: &SMatrix<f64, NX, NX>,
    b: &SMatrix<f64, NX, NU>,
    ts: f64,
) -> Option<(SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>)> {
    assert!(K == NX + NU, "K must be NX + NU");
    let mut m = SMatrix::<f64, K, K>::zeros();
    m.fixed_view_mut::<NX, NX>(0, 0).copy_from(&(a * ts));
    m.fixed_view_mut::<NX, NU>(0, NX).copy_from(&(b * ts));
    let e = expm(&m)?;
    Some((
        e.fixed_view::<NX, NX>(0, 0).into_owned(),
        e.fixed_view::<NX, NU>(0, NX).into_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3};

    #[test]
    fn expm_of_a_rotation_generator_and_a_nilpotent() {
        let t = 0.7f64;
        let m = Matrix2::new(0.0, -t, t, 0.0);
        let e = expm(&m).unwrap();
        assert!((e - Matrix2::new(t.cos(), -t.sin(), t.sin(), t.cos())).amax() < 1e-14);
        let n = Matrix3::new(0.0, 30.0, 0.0, 0.0, 0.0, 30.0, 0.0, 0.0, 0.0);
        let e = expm(&n).unwrap();
        let expected = Matrix3::new(1.0, 30.0, 450.0, 0.0, 1.0, 30.0, 0.0, 0.0, 1.0);
        assert!((e - expected).amax() < 1e-10);
        assert!(expm(&Matrix2::new(f64::NAN, 0.0, 0.0, 0.0)).is_none());
    }

    #[test]
    fn zoh_of_a_double_integrator() {
        // x = [p; v], xdot = [v; u]: Phi = [[1, T], [0, 1]], Gamma = [T^2 / 2; T].
        let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        let b = nalgebra::Vector2::new(0.0, 1.0);
        let (phi, gamma) = discretise::<2, 1, 3>(&a, &b, 0.1).unwrap();
        assert!((phi - Matrix2::new(1.0, 0.1, 0.0, 1.0)).amax() < 1e-15);
        assert!((gamma - nalgebra::Vector2::new(0.005, 0.1)).amax() < 1e-15);
    }

    #[test]
    fn impedance_model_matches_a_fine_euler_integration() {
        let lambda_inv = Matrix3::new(0.5, 0.1, 0.0, 0.1, 0.4, 0.05, 0.0, 0.05, 0.8);
        let xi = Matrix3::new(0.01, 0.0, 0.02, 0.0, -0.01, 0.0, 0.0, 0.03, 0.0);
        let gains = Gains::<3>::critically_damped(150.0);
        let (a, b) = continuous_model::<3, 6>(&lambda_inv, &xi, &gains);
        let (phi, gamma) = discretise::<6, 3, 9>(&a, &b, 0.1).unwrap();
        let x0 = nalgebra::Vector6::new(0.01, -0.02, 0.03, 0.1, 0.0, -0.1);
        let u = nalgebra::Vector3::new(1.0, -2.0, 0.5);
        let mut x = x0;
        let steps = 100_000;
        let h = 0.1 / steps as f64;
        for _ in 0..steps {
            let k1 = a * x + b * u;
            let k2 = a * (x + k1 * (h / 2.0)) + b * u;
            x += k2 * h;
        }
        assert!((phi * x0 + gamma * u - x).amax() < 1e-9);
    }
    /// Critical damping for unit inertia: D = 2 sqrt(K), damping ratio 1.
    #[test]
    fn critically_damped_gains_have_damping_ratio_one() {
        let g = Gains::<3>::critically_damped(150.0);
        for i in 0..3 {
            assert_eq!(g.stiffness[i], 150.0);
            let zeta = g.damping[i] / (2.0 * g.stiffness[i].sqrt());
            assert!((zeta - 1.0).abs() < 1e-15, "{zeta}");
        }
    }

    /// The model written as block matrices, independently of the loops:
    /// A = [[0, I], [-Lambda^-1 K, -(Lambda^-1 D + Xi)]], B = [0; -Lambda^-1]
    /// (pvi-math.md section 1), with a full Lambda^-1, a non-zero Xi and
    /// distinct gains per axis.
    #[test]
    fn the_continuous_model_is_the_block_impedance_model() {
        let lambda_inv = Matrix3::new(0.5, 0.1, 0.0, 0.1, 0.4, 0.05, 0.0, 0.05, 0.8);
        let xi = Matrix3::new(0.01, 0.2, 0.02, -0.1, -0.01, 0.0, 0.0, 0.03, 0.3);
        let gains = Gains {
            stiffness: nalgebra::Vector3::new(100.0, 150.0, 200.0),
            damping: nalgebra::Vector3::new(20.0, 25.0, 30.0),
        };
        let (a, b) = continuous_model::<3, 6>(&lambda_inv, &xi, &gains);
        let k = Matrix3::from_diagonal(&gains.stiffness);
        let d = Matrix3::from_diagonal(&gains.damping);
        let lower_left = -lambda_inv * k;
        let lower_right = -(lambda_inv * d + xi);
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(a[(i, j)], 0.0);
                assert_eq!(a[(i, 3 + j)], if i == j { 1.0 } else { 0.0 });
                assert!((a[(3 + i, j)] - lower_left[(i, j)]).abs() < 1e-12);
                assert!((a[(3 + i, 3 + j)] - lower_right[(i, j)]).abs() < 1e-12);
                assert_eq!(b[(i, j)], 0.0);
                assert_eq!(b[(3 + i, j)], -lambda_inv[(i, j)]);
            }
        }
    }

    /// A large norm needs the scaling and squaring: exp of a rotation
    /// generator by 20 rad is still the rotation, to rounding.
    #[test]
    fn expm_scales_and_squares_a_large_norm() {
        let t = 20.0f64;
        let e = expm(&Matrix2::new(0.0, -t, t, 0.0)).unwrap();
        assert!((e - Matrix2::new(t.cos(), -t.sin(), t.sin(), t.cos())).amax() < 1e-12);
        // and a diagonal with a large entry: exp(-30) and exp(3)
        let d = expm(&Matrix2::new(-30.0, 0.0, 0.0, 3.0)).unwrap();
        assert!((d[(0, 0)] / (-30.0f64).exp() - 1.0).abs() < 1e-12);
        assert!((d[(1, 1)] / 3.0f64.exp() - 1.0).abs() < 1e-13);
    }

    /// A singular system has no solution (a zero pivot is refused, not divided by).
    #[test]
    fn a_singular_system_is_refused() {
        let zero = Matrix2::<f64>::zeros();
        assert!(solve_square(zero, Matrix2::identity()).is_none());
        let rank_one = Matrix2::new(1.0, 2.0, 2.0, 4.0);
        assert!(solve_square(rank_one, Matrix2::identity()).is_none());
        let x = solve_square(Matrix2::new(2.0, 1.0, 1.0, 3.0), Matrix2::identity()).unwrap();
        assert!((x * Matrix2::new(2.0, 1.0, 1.0, 3.0) - Matrix2::identity()).amax() < 1e-15);
    }
}
