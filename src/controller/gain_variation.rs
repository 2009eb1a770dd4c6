//! The impedance gains as the QP's inputs: a 1-step baseline that varies
//! the impedance instead of adding a force (docs/paper-comparison.md).
//!
//! The nominal impedance force is F = K e + D e_dot (section 1, with the
//! damping offset of the absolute-velocity law added to the damper's term).
//! Scaling each stiffness by (1 + a_i) and each damping by (1 + a_{D+i})
//! adds
//!
//! ```text
//! F_mod = [diag(K e), diag(D e_dot)] a                       (2D inputs)
//! ```
//!
//! so the model x+ = Phi x + Gamma (u_ref + F_mod) is affine in a with
//! Gamma [diag(K e), diag(D e_dot)] as its input matrix and Gamma u_ref as
//! its offset. The QP minimises |a|^2 (and the state's deviation) under the
//! same barrier rows; its spec (`panda_one_step_gains`) keeps each
//! stiffness between zero and twice its nominal and each damping between
//! zero and 21 times it. The columns are frozen at the current state, so
//! the form is exact for N = 1, the baseline's horizon. A gain can only
//! scale the force already acting on its axis: where the spring and the
//! damper push straight at the obstacle, the arm can be stopped but not
//! steered round it. With damping on the velocity error (the default law)
//! a well-tracking arm has almost no damper force to scale; the paper's
//! law, -D pdot, gives the gains their braking authority.

use super::{clip, CartesianMpc};
use crate::qp::MpcQp;
use nalgebra::{SMatrix, SVector};

/// The force per unit relative change of each gain at one state.
#[derive(Clone, Copy, Debug)]
pub struct GainColumns<const D: usize> {
    /// K_i e_i: the spring's force on axis i.
    pub spring: SVector<f64, D>,
    /// D_i e_dot_i (plus the damping offset): the damper's.
    pub damper: SVector<f64, D>,
}

impl<const D: usize> GainColumns<D> {
    /// F_mod for the relative gain changes `a` (stiffnesses, then dampings).
    pub fn force(&self, a: impl Fn(usize) -> f64) -> SVector<f64, D> {
        SVector::from_fn(|i, _| self.spring[i] * a(i) + self.damper[i] * a(D + i))
    }

    /// Entry (r, c) of Gamma [diag(K e), diag(D e_dot)].
    pub fn gamma_entry<const NX: usize>(
        &self,
        gamma: &SMatrix<f64, NX, D>,
        r: usize,
        c: usize,
    ) -> f64 {
        if c < D {
            gamma[(r, c)] * self.spring[c]
        } else {
            gamma[(r, c - D)] * self.damper[c - D]
        }
    }
}

impl<S: MpcQp, const D: usize, const NX: usize, const K: usize> CartesianMpc<S, D, NX, K> {
    /// The spring's and the damper's force per unit gain change at (t, p, pdot).
    pub(super) fn gain_columns(
        &self,
        t: f64,
        p: &SVector<f64, D>,
        pdot: &SVector<f64, D>,
    ) -> GainColumns<D> {
        let (p_d, v_d) = self.reference.at(t);
        let g = &self.settings.gains;
        GainColumns {
            spring: (p_d - p).component_mul(&g.stiffness),
            damper: (v_d - pdot).component_mul(&g.damping) + self.damping_offset(t),
        }
    }

    /// The solved gain changes as forces, kept as the plan (in the form the
    /// fallback reads: F_mod + F_ext + the damping offset), and this tick's
    /// F_mod from the first stage.
    pub(super) fn take_gain_plan(
        &mut self,
        t: f64,
        f_ext: &SVector<f64, D>,
        columns: &GainColumns<D>,
    ) -> SVector<f64, D> {
        let (n, _, _, _) = self.qp.dims();
        let offset = f_ext + self.known_force(t);
        for j in 0..n {
            self.plan[j] = columns.force(|i| self.qp.input(j, i)) + offset;
        }
        self.plan_len = n;
        self.plan_time = t;
        clip(self.plan[0] - offset, self.settings.f_mod_limit)
    }
}

#[cfg(test)]
mod tests {
    use super::GainColumns;
    use nalgebra::{SMatrix, SVector};

    /// Gamma [diag(K e), diag(D e_dot)] a is Gamma F_mod(a): the QP's model
    /// of a gain change is the force that change makes.
    #[test]
    fn the_input_matrix_maps_gain_changes_to_their_force() {
        let columns = GainColumns::<3> {
            spring: SVector::from([1.5, -0.2, 3.0]),
            damper: SVector::from([-0.7, 0.4, 0.0]),
        };
        let gamma = SMatrix::<f64, 6, 3>::from_fn(|r, c| (r * 3 + c) as f64 * 0.1 - 0.4);
        let a = [0.3, -1.0, 0.5, 2.0, -0.25, 7.0];
        let force = columns.force(|i| a[i]);
        assert_eq!(
            force,
            SVector::from([1.5 * 0.3 - 0.7 * 2.0, 0.2 - 0.1, 1.5])
        );
        let expected = gamma * force;
        for r in 0..6 {
            let mapped: f64 = (0..6)
                .map(|c| columns.gamma_entry(&gamma, r, c) * a[c])
                .sum();
            assert!((mapped - expected[r]).abs() < 1e-12, "row {r}");
        }
    }
}
