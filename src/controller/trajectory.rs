//! The reference the controller tracks: piecewise linear in time.

use super::ConfigError;
use nalgebra::SVector;

/// Most waypoints of a reference trajectory.
pub const MAX_WAYPOINTS: usize = 8;

/// A piecewise-linear reference in time, held after its last waypoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trajectory<const D: usize> {
    times: [f64; MAX_WAYPOINTS],
    points: [SVector<f64, D>; MAX_WAYPOINTS],
    len: usize,
    /// The trajectory repeats with this period (s; 0: it holds its last point).
    period: f64,
}

impl<const D: usize> Trajectory<D> {
    /// From (time, point) pairs in increasing time (at most MAX_WAYPOINTS).
    pub fn new(waypoints: &[(f64, SVector<f64, D>)]) -> Result<Self, ConfigError> {
        if waypoints.is_empty() || waypoints.len() > MAX_WAYPOINTS {
            return Err(ConfigError::WaypointCount {
                found: waypoints.len(),
            });
        }
        let mut t = Trajectory {
            times: [0.0; MAX_WAYPOINTS],
            points: [SVector::zeros(); MAX_WAYPOINTS],
            len: 0,
            period: 0.0,
        };
        for (i, (time, p)) in waypoints.iter().enumerate() {
            if i > 0 && *time <= t.times[i - 1] {
                return Err(ConfigError::WaypointOrder {
                    index: i,
                    time: *time,
                });
            }
            t.times[i] = *time;
            t.points[i] = *p;
            t.len += 1;
        }
        Ok(t)
    }

    /// Straight line from `from` to `to` between t0 and t0 + duration.
    pub fn line(from: SVector<f64, D>, to: SVector<f64, D>, t0: f64, duration: f64) -> Self {
        Trajectory::new(&[(t0, from), (t0 + duration, to)]).expect("two increasing waypoints")
    }

    /// (p_d, v_d) at time t.
    pub fn at(&self, t: f64) -> (SVector<f64, D>, SVector<f64, D>) {
        let t = if self.period > 0.0 && t > 0.0 {
            t % self.period
        } else {
            t
        };
        if t < self.times[0] || self.len == 1 {
            return (self.points[0], SVector::zeros());
        }
        for i in 1..self.len {
            if t <= self.times[i] {
                let dt = self.times[i] - self.times[i - 1];
                let v = (self.points[i] - self.points[i - 1]) / dt;
                return (self.points[i - 1] + v * (t - self.times[i - 1]), v);
            }
        }
        (self.points[self.len - 1], SVector::zeros())
    }

    /// The same waypoints repeated every `period` seconds from t = 0 (a
    /// cycle: its last point should be its first); 0 or a non-finite
    /// period leaves it as it is.
    pub fn repeating(mut self, period: f64) -> Self {
        self.period = if period.is_finite() && period > 0.0 {
            period
        } else {
            0.0
        };
        self
    }
}
