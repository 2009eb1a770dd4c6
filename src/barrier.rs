//! The linearised safety barrier (pvi-math.md section 2, paper (26)-(39)).
//!
//! ```text
//! h(p) = ||p - p_obs||^2 - D_s^2 >= 0                                  (26)
//! p_int = p_obs + D_s (p - p_obs) / ||p - p_obs||,  n = p_int - p_obs
//! n'(p + pdot / gamma - p_int) >= 0                                     (36)
//! => a' x_j <= b_j,  a = [n', n' / gamma],
//!    b_j = n'(p_d(t_k + j Ts) + v_d(t_k + j Ts) / gamma - p_int,j)
//! ```
//!
//! For a moving obstacle the tangent plane moves with it:
//! p_int,j = p_obs,j + n, with n fixed at the current time.

use nalgebra::SVector;

/// A spherical keep-out region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle<const D: usize> {
    pub centre: SVector<f64, D>,
    /// Constant velocity (zero for a fixed obstacle).
    pub velocity: SVector<f64, D>,
    /// Safety distance D_s.
    pub radius: f64,
}

impl<const D: usize> Obstacle<D> {
    pub fn fixed(centre: SVector<f64, D>, radius: f64) -> Self {
        Obstacle {
            centre,
            velocity: SVector::zeros(),
            radius,
        }
    }

    /// Centre at time t (constant velocity from t = 0).
    pub fn centre_at(&self, t: f64) -> SVector<f64, D> {
        self.centre + self.velocity * t
    }

    /// h = ||p - p_obs||^2 - D_s^2 at time t (26).
    pub fn h(&self, p: &SVector<f64, D>, t: f64) -> f64 {
        (p - self.centre_at(t)).norm_squared() - self.radius * self.radius
    }

    /// Distance from p to the centre.
    pub fn distance(&self, p: &SVector<f64, D>, t: f64) -> f64 {
        (p - self.centre_at(t)).norm()
    }

    /// The normal n = p_int - p_obs (length D_s) at p and time t. At the
    /// centre itself the direction is undefined: `None`.
    pub fn normal(&self, p: &SVector<f64, D>, t: f64) -> Option<SVector<f64, D>> {
        let d = p - self.centre_at(t);
        let len = d.norm();
        (len > 1e-12 && len.is_finite()).then(|| d * (self.radius / len))
    }
}

/// One barrier row: a (2D entries) and the per-stage right-hand side.
pub struct BarrierRow<const D: usize> {
    pub normal: SVector<f64, D>,
    pub gamma: f64,
}

impl<const D: usize> BarrierRow<D> {
    /// Row a = [n', n' / gamma] of the state-constraint matrix.
    pub fn a(&self, k: usize) -> f64 {
        if k < D {
            self.normal[k]
        } else {
            self.normal[k - D] / self.gamma
        }
    }

    /// b_j for the reference (p_d, v_d) at the stage's time and the obstacle
    /// centre there.
    pub fn b(&self, p_d: &SVector<f64, D>, v_d: &SVector<f64, D>, centre: &SVector<f64, D>) -> f64 {
        let p_int = centre + self.normal;
        self.normal.dot(&(p_d + v_d / self.gamma - p_int))
    }
}
