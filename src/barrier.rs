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
//! For a moving obstacle the tangent plane moves with it,
//! p_int,j = p_obs,j + n with n fixed at the current time, and the barrier's
//! rate is the relative one, dh/dt = 2 (p - p_obs)'(pdot - v_obs):
//!
//! ```text
//! n'(p + (pdot - v_obs) / gamma - p_int) >= 0
//! => b_j = n'(p_d + (v_d - v_obs) / gamma - p_int,j)
//! ```
//!
//! (the paper's (43) with a position-varying rho_obs, its section VII; at
//! rest v_obs = 0 and this is (36)-(39)).
//!
//! The row of stage j is evaluated at t_j alone, but guards the interval
//! [t_{j-1}, t_j] before it: p_obs,j is the centre of that interval
//! furthest toward the robot along n ([`Obstacle::guarding_centre`]), so
//! that a sphere receding between two stages is planned against where it
//! starts the interval.
//!
//! Two readings of the paper are kept as variants ([`BarrierForm`]) for the
//! comparison with it (docs/paper-comparison.md): p_int on the line through
//! the base frame's origin and rho_obs instead of through the robot, and
//! the barrier without its n' pdot / gamma term.

use nalgebra::SVector;

/// Where the barrier is linearised, (38)-(39): p_int is "the intersection
/// between the vector rho_obs-bar and the sphere, the closest of these two
/// points to the robot".
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Linearisation {
    /// rho_obs-bar is the line through the robot and the centre: p_int is
    /// the sphere's point nearest the robot, and the plane turns with it.
    #[default]
    Nearest,
    /// rho_obs-bar is the line through the base frame's origin and the
    /// centre: p_int is whichever of its two points on the sphere is nearer
    /// the robot, a plane fixed in space (it flips when the robot passes
    /// the plane through the centre normal to that line).
    BaseRay,
}

impl Linearisation {
    /// The scenario's spelling (`"nearest"`, `"base_ray"`), or `None`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "nearest" => Some(Linearisation::Nearest),
            "base_ray" => Some(Linearisation::BaseRay),
            _ => None,
        }
    }
}

/// Which barrier the controller's rows encode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BarrierForm {
    /// Where the sphere is linearised.
    pub linearisation: Linearisation,
    /// Keep the n' pdot / gamma term of (36) (the default); without it the
    /// row is the position constraint n'(p - p_int) >= 0 alone.
    pub velocity_term: bool,
}

impl Default for BarrierForm {
    fn default() -> Self {
        BarrierForm {
            linearisation: Linearisation::Nearest,
            velocity_term: true,
        }
    }
}

/// A spherical keep-out region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle<const D: usize> {
    /// Centre at t = 0.
    pub centre: SVector<f64, D>,
    /// Constant velocity (zero for a fixed obstacle).
    pub velocity: SVector<f64, D>,
    /// Safety distance D_s.
    pub radius: f64,
}

impl<const D: usize> Obstacle<D> {
    /// An obstacle at rest.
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

    /// The centre that a row at the end of [t_start, t_end] guards against:
    /// of the centres over the interval, the one furthest along the normal
    /// toward the robot (max n'p_obs, which gives the tightest b). The motion
    /// is linear, so it is an end: the later one for a sphere approaching
    /// along n, the earlier one for a receding sphere. With the later one
    /// alone, a row 0.1 s ahead plans against where a receding sphere will
    /// be and lets the arm into where it is now.
    pub fn guarding_centre(
        &self,
        normal: &SVector<f64, D>,
        t_start: f64,
        t_end: f64,
    ) -> SVector<f64, D> {
        if normal.dot(&self.velocity) >= 0.0 {
            self.centre_at(t_end)
        } else {
            self.centre_at(t_start)
        }
    }

    /// The normal n = p_int - p_obs (length D_s) for the reading `how`.
    pub fn normal_by(
        &self,
        p: &SVector<f64, D>,
        t: f64,
        how: Linearisation,
    ) -> Option<SVector<f64, D>> {
        match how {
            Linearisation::Nearest => self.normal(p, t),
            Linearisation::BaseRay => {
                let centre = self.centre_at(t);
                let len = centre.norm();
                if !(len > 1e-12 && len.is_finite()) {
                    return self.normal(p, t);
                }
                let n = centre * (self.radius / len);
                // Of p_obs +- n, the point nearer p.
                Some(if (p - centre).dot(&n) >= 0.0 { n } else { -n })
            }
        }
    }
}

/// One barrier row: a (2D entries) and the per-stage right-hand side.
pub struct BarrierRow<const D: usize> {
    /// The normal n (length D_s, or D_s + margin when planning).
    pub normal: SVector<f64, D>,
    /// The barrier's decay rate gamma (eq. 28).
    pub gamma: f64,
    /// With the n' pdot / gamma term (36) or without it.
    pub velocity_term: bool,
}

impl<const D: usize> BarrierRow<D> {
    /// Row a = [n', n' / gamma] of the state-constraint matrix.
    pub fn a(&self, k: usize) -> f64 {
        if k < D {
            self.normal[k]
        } else if self.velocity_term {
            self.normal[k - D] / self.gamma
        } else {
            0.0
        }
    }

    /// b_j for the reference (p_d, v_d) at the stage's time, the obstacle's
    /// centre there and its velocity.
    pub fn b(
        &self,
        p_d: &SVector<f64, D>,
        v_d: &SVector<f64, D>,
        centre: &SVector<f64, D>,
        obstacle_velocity: &SVector<f64, D>,
    ) -> f64 {
        let p_int = centre + self.normal;
        if self.velocity_term {
            self.normal
                .dot(&(p_d + (v_d - obstacle_velocity) / self.gamma - p_int))
        } else {
            self.normal.dot(&(p_d - p_int))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn sphere() -> Obstacle<3> {
        Obstacle {
            centre: Vector3::new(0.5, 0.1, 0.2),
            velocity: Vector3::new(0.1, -0.2, 0.0),
            radius: 0.05,
        }
    }

    /// h (26) is zero on the sphere, positive outside, negative inside, at
    /// the centre's position at that time; the distance is the norm.
    #[test]
    fn h_and_distance_follow_the_moving_centre() {
        let o = sphere();
        let t = 2.0;
        let centre = Vector3::new(0.7, -0.3, 0.2);
        assert!((o.centre_at(t) - centre).norm() < 1e-15);
        assert_eq!(o.centre_at(0.0), o.centre);
        let on = centre + Vector3::new(0.03, 0.04, 0.0); // |.| = 0.05
        assert!(o.h(&on, t).abs() < 1e-15, "{}", o.h(&on, t));
        let out = centre + Vector3::new(0.3, 0.4, 0.0); // |.| = 0.5
        assert!((o.h(&out, t) - (0.25 - 0.0025)).abs() < 1e-14);
        assert!(o.h(&centre, t) + 0.0025 < 1e-15);
        assert!((o.distance(&out, t) - 0.5).abs() < 1e-15);
        let fixed = Obstacle::fixed(o.centre, o.radius);
        assert_eq!(fixed.centre_at(5.0), o.centre);
        assert_eq!(fixed.velocity, Vector3::zeros());
    }

    /// A row guards the interval before its stage: against a sphere coming
    /// toward the robot its later centre, against a receding one its
    /// earlier, either way the centre with the larger n'p_obs.
    #[test]
    fn the_guarding_centre_is_the_end_of_the_interval_nearest_the_robot() {
        let o = sphere();
        let (t0, t1) = (1.0, 1.1);
        let toward = o.velocity;
        let away = -o.velocity;
        assert_eq!(o.guarding_centre(&toward, t0, t1), o.centre_at(t1));
        assert_eq!(o.guarding_centre(&away, t0, t1), o.centre_at(t0));
        for n in [toward, away, Vector3::new(0.3, -0.2, 0.9)] {
            let c = o.guarding_centre(&n, t0, t1);
            for k in 0..=10 {
                let t = t0 + (t1 - t0) * k as f64 / 10.0;
                assert!(n.dot(&c) >= n.dot(&o.centre_at(t)) - 1e-15);
            }
        }
        let fixed = Obstacle::fixed(o.centre, o.radius);
        assert_eq!(fixed.guarding_centre(&away, t0, t1), o.centre);
    }

    /// n = p_int - p_obs has the length D_s and points from the centre to
    /// p; at the centre (or a non-finite p) it is undefined.
    #[test]
    fn the_normal_has_the_safety_length_and_points_outward() {
        let o = sphere();
        let p = o.centre + Vector3::new(0.0, 0.3, 0.4);
        let n = o.normal(&p, 0.0).expect("defined away from the centre");
        assert!((n.norm() - o.radius).abs() < 1e-15);
        assert!((n - Vector3::new(0.0, 0.03, 0.04)).norm() < 1e-15);
        assert_eq!(o.normal(&o.centre, 0.0), None);
        assert_eq!(o.normal(&Vector3::new(f64::NAN, 0.0, 0.0), 0.0), None);
        let close = o.centre + Vector3::new(1e-11, 0.0, 0.0);
        assert!(
            o.normal(&close, 0.0).is_some(),
            "only the centre itself is excluded"
        );
    }

    /// a = [n', n' / gamma] and b_j = n'(p_d + v_d / gamma - p_int): the
    /// row a'x_j <= b_j with x_j = [p_d - p; v_d - v] is (36),
    /// n'(p + v / gamma - p_int) >= 0.
    #[test]
    fn the_row_is_the_linearised_barrier() {
        let o = sphere();
        let (p, v) = (Vector3::new(0.6, 0.2, 0.3), Vector3::new(-0.2, 0.1, 0.05));
        let n = o.normal(&p, 0.0).unwrap();
        let row = BarrierRow {
            normal: n,
            gamma: 4.0,
            velocity_term: true,
        };
        for k in 0..3 {
            assert_eq!(row.a(k), n[k]);
            assert_eq!(row.a(3 + k), n[k] / 4.0);
        }
        // n'v_d != 0, so that b's velocity term counts
        let (p_d, v_d) = (
            Vector3::new(0.55, 0.12, 0.25),
            Vector3::new(0.1, 0.05, -0.02),
        );
        assert!(n.dot(&v_d).abs() > 1e-3);
        let x: Vec<f64> = (p_d - p).iter().chain((v_d - v).iter()).copied().collect();
        let lhs: f64 = (0..6).map(|k| row.a(k) * x[k]).sum();
        let b = row.b(&p_d, &v_d, &o.centre, &o.velocity);
        // the relative velocity: the obstacle moves
        assert!(n.dot(&o.velocity).abs() > 1e-3);
        let barrier = n.dot(&(p + (v - o.velocity) / 4.0 - (o.centre + n)));
        // a'x <= b  <=>  barrier >= 0, with the same slack
        assert!((b - lhs - barrier).abs() < 1e-15, "{b} {lhs} {barrier}");
    }

    /// Without the velocity term the row is n'(p - p_int) >= 0 alone.
    #[test]
    fn without_the_velocity_term_the_row_bounds_the_position() {
        let o = sphere();
        let p = Vector3::new(0.6, 0.2, 0.3);
        let n = o.normal(&p, 0.0).unwrap();
        let row = BarrierRow {
            normal: n,
            gamma: 4.0,
            velocity_term: false,
        };
        let (p_d, v_d) = (Vector3::new(0.55, 0.12, 0.25), Vector3::new(0.1, 0.05, 0.0));
        let x: Vec<f64> = (p_d - p)
            .iter()
            .chain([1.0, -2.0, 3.0].iter())
            .copied()
            .collect();
        let lhs: f64 = (0..6).map(|k| row.a(k) * x[k]).sum();
        let b = row.b(&p_d, &v_d, &o.centre, &o.velocity);
        let barrier = n.dot(&(p - (o.centre + n)));
        assert!((b - lhs - barrier).abs() < 1e-15, "{b} {lhs} {barrier}");
    }

    /// The base-ray reading puts p_int on the line through the origin and
    /// the centre, on the side of the robot, whatever the robot's direction.
    #[test]
    fn the_base_ray_normal_lies_on_the_line_through_the_origin() {
        let o = Obstacle::fixed(Vector3::new(0.4, 0.0, 0.45), 0.05);
        let axis = o.centre / o.centre.norm();
        let near = Vector3::new(0.3, -0.1, 0.35); // nearer the origin
        let far = Vector3::new(0.5, 0.1, 0.6);
        let n_near = o.normal_by(&near, 0.0, Linearisation::BaseRay).unwrap();
        let n_far = o.normal_by(&far, 0.0, Linearisation::BaseRay).unwrap();
        assert!((n_near + axis * 0.05).norm() < 1e-15, "{n_near}");
        assert!((n_far - axis * 0.05).norm() < 1e-15, "{n_far}");
        // moving along the plane normal to the axis keeps the plane
        let along = near + Vector3::new(0.0, 0.2, 0.0);
        assert_eq!(
            o.normal_by(&along, 0.0, Linearisation::BaseRay),
            Some(n_near)
        );
        assert_eq!(
            o.normal_by(&near, 0.0, Linearisation::Nearest),
            o.normal(&near, 0.0)
        );
    }
}
