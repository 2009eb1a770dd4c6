//! Kinematics and dynamics of the Panda as a serial chain of seven links,
//! with the first N joints active (N = 7: the full arm; N = 6: joint 7 locked
//! at a fixed angle, the paper's model, whose flange Jacobian is square).
//!
//! All quantities are in base-frame coordinates. Gravity is `params.gravity`
//! ([0, 0, -9.81]). The equation of motion is
//!
//! ```text
//! M(q) qdd + C(q, qd) qd + G(q) = tau + J(q)' F_ext          (paper (1))
//! ```

use super::params::{InertialSet, PandaParams};
use super::spatial::{body_coriolis, crf, crm, spatial_inertia};
use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

/// The Panda with N active joints.
#[derive(Clone, Debug)]
pub struct Panda<const N: usize> {
    /// The parameters the model was built from.
    pub params: PandaParams,
    /// Angle of joint 7 when it is locked (N = 6).
    pub locked_angle: f64,
}

/// Everything one control tick needs at (q, qd), computed by [`Panda::evaluate`].
#[derive(Clone, Debug)]
pub struct ModelState<const N: usize> {
    /// Rotation of each link frame 1..7 in the base frame.
    pub link_rotations: [Matrix3<f64>; 7],
    /// Origin of each link frame 1..7.
    pub link_positions: [Vector3<f64>; 7],
    /// Flange (panda_link8) position and rotation.
    pub position: Vector3<f64>,
    /// Orientation of the flange in the base frame.
    pub rotation: Matrix3<f64>,
    /// Geometric Jacobian at the flange, linear rows first.
    pub jacobian: SMatrix<f64, 6, N>,
    /// Its time derivative at (q, qd).
    pub jacobian_dot: SMatrix<f64, 6, N>,
    /// M(q).
    pub mass_matrix: SMatrix<f64, N, N>,
    /// C(q, qd) with dM/dt - 2C skew-symmetric.
    pub coriolis_matrix: SMatrix<f64, N, N>,
    /// g(q), the gravity torques.
    pub gravity: SVector<f64, N>,
    /// Flange velocity [v; w].
    pub flange_velocity: Vector6<f64>,
}

impl Panda<7> {
    /// The full arm with the identified inertials.
    pub fn full() -> Self {
        let params = PandaParams::load(InertialSet::Primary).expect("embedded parameters parse");
        let locked_angle = params.locked_angle;
        Panda {
            params,
            locked_angle,
        }
    }
}

impl Panda<6> {
    /// Joint 7 locked at the parameter file's angle (pi/2).
    pub fn locked() -> Self {
        let params = PandaParams::load(InertialSet::Primary).expect("embedded parameters parse");
        let locked_angle = params.locked_angle;
        Panda {
            params,
            locked_angle,
        }
    }
}

impl<const N: usize> Panda<N> {
    /// A model from explicit parameters; `locked_angle` is used when N = 6.
    pub fn with_params(params: PandaParams, locked_angle: f64) -> Self {
        Panda {
            params,
            locked_angle,
        }
    }

    /// Angle of joint i (0-based) for the active vector q.
    fn angle(&self, q: &SVector<f64, N>, i: usize) -> f64 {
        if i < N {
            q[i]
        } else {
            self.locked_angle
        }
    }

    /// Forward kinematics of every link frame: (rotations, origins).
    pub fn link_frames(&self, q: &SVector<f64, N>) -> ([Matrix3<f64>; 7], [Vector3<f64>; 7]) {
        let mut rotations = [Matrix3::identity(); 7];
        let mut positions = [Vector3::zeros(); 7];
        let (mut r, mut p) = (Matrix3::identity(), Vector3::zeros());
        for (i, joint) in self.params.joints.iter().enumerate() {
            let (s, c) = self.angle(q, i).sin_cos();
            let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
            p += r * joint.origin;
            r = r * joint.rotation * rz;
            rotations[i] = r;
            positions[i] = p;
        }
        (rotations, positions)
    }

    /// Flange pose (position, rotation).
    pub fn flange_pose(&self, q: &SVector<f64, N>) -> (Vector3<f64>, Matrix3<f64>) {
        let (rs, ps) = self.link_frames(q);
        (
            ps[6] + rs[6] * self.params.flange_origin,
            rs[6] * self.params.flange_rotation,
        )
    }

    /// Kinematics, mass matrix, Coriolis matrix and gravity at (q, qd).
    pub fn evaluate(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> ModelState<N> {
        let (rotations, positions) = self.link_frames(q);
        let position = positions[6] + rotations[6] * self.params.flange_origin;
        let rotation = rotations[6] * self.params.flange_rotation;
        // Joint axes S_j = [z_j; p_j x z_j], body velocities v_k, dS_j/dt = v_j x S_j.
        let mut axes = [Vector6::zeros(); 7];
        let mut axes_dot = [Vector6::zeros(); 7];
        let mut velocities = [Vector6::zeros(); 7];
        let mut inertias = [Matrix6::zeros(); 7];
        let mut v = Vector6::zeros();
        for k in 0..7 {
            let z = rotations[k].column(2).into_owned();
            let s = Vector6::new(z.x, z.y, z.z, 0.0, 0.0, 0.0);
            let lin = positions[k].cross(&z);
            axes[k] = Vector6::new(s[0], s[1], s[2], lin.x, lin.y, lin.z);
            if k < N {
                v += axes[k] * qd[k];
                axes_dot[k] = crm(&v) * axes[k];
            }
            velocities[k] = v;
            let link = &self.params.links[k];
            let c = positions[k] + rotations[k] * link.com;
            let ic = rotations[k] * link.inertia * rotations[k].transpose();
            inertias[k] = spatial_inertia(link.mass, &c, &ic);
        }
        // Flange Jacobian: linear column z_j x (p_e - p_j) = S_lin + S_ang x p_e.
        let mut jacobian = SMatrix::<f64, 6, N>::zeros();
        let mut jacobian_dot = SMatrix::<f64, 6, N>::zeros();
        let vel = velocities[6];
        let w_e = Vector3::new(vel[0], vel[1], vel[2]);
        let pdot_e = Vector3::new(vel[3], vel[4], vel[5]) + w_e.cross(&position);
        for j in 0..N {
            let (s, sd) = (&axes[j], &axes_dot[j]);
            let (w, l) = (
                Vector3::new(s[0], s[1], s[2]),
                Vector3::new(s[3], s[4], s[5]),
            );
            let (wd, ld) = (
                Vector3::new(sd[0], sd[1], sd[2]),
                Vector3::new(sd[3], sd[4], sd[5]),
            );
            let lin = l + w.cross(&position);
            let lin_dot = ld + wd.cross(&position) + w.cross(&pdot_e);
            jacobian.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
            jacobian.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
            jacobian_dot
                .fixed_view_mut::<3, 1>(0, j)
                .copy_from(&lin_dot);
            jacobian_dot.fixed_view_mut::<3, 1>(3, j).copy_from(&wd);
        }
        // Composite rigid body: M_ij = S_i' Ic_max(i,j) S_j, Ic_m = sum_{k >= m} I_k.
        let mut composite = [Matrix6::zeros(); 7];
        let mut acc = Matrix6::zeros();
        for k in (0..7).rev() {
            acc += inertias[k];
            composite[k] = acc;
        }
        let mut mass_matrix = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            for j in i..N {
                let m = (axes[i].transpose() * composite[j] * axes[j])[0];
                mass_matrix[(i, j)] = m;
                mass_matrix[(j, i)] = m;
            }
        }
        // Coriolis matrix (Echeandia & Wensing 2021): C = sum_k J_k' (I_k dJ_k + B_k J_k),
        // with J_k = [S_1 .. S_min(k, N)], dJ_k its derivative. Summed over the bodies
        // k >= m = max(i, j) that both joints move, as the mass matrix is (composites
        // Ic_m and Bc_m = sum_{k >= m} B_k): C_ij = S_i' (Ic_m dS_j + Bc_m S_j).
        let mut coriolis_composite = [Matrix6::zeros(); 7];
        let mut acc = Matrix6::zeros();
        for k in (0..7).rev() {
            acc += body_coriolis(&inertias[k], &velocities[k]);
            coriolis_composite[k] = acc;
        }
        let mut coriolis_matrix = SMatrix::<f64, N, N>::zeros();
        for j in 0..N {
            // i <= j: m = j, one vector per column
            let w = composite[j] * axes_dot[j] + coriolis_composite[j] * axes[j];
            for i in 0..=j {
                coriolis_matrix[(i, j)] = axes[i].dot(&w);
            }
        }
        // i > j: m = i, C_ij = (Ic_i S_i)' dS_j + (Bc_i' S_i)' S_j (Ic_i symmetric)
        for i in 1..N {
            let u = composite[i] * axes[i];
            let v = coriolis_composite[i].transpose() * axes[i];
            for j in 0..i {
                coriolis_matrix[(i, j)] = u.dot(&axes_dot[j]) + v.dot(&axes[j]);
            }
        }
        // Gravity: G_j = -S_j' sum_{k >= j} I_k a_g, a_g = [0; g].
        let g = self.params.gravity;
        let a_g = Vector6::new(0.0, 0.0, 0.0, g.x, g.y, g.z);
        let mut gravity = SVector::<f64, N>::zeros();
        for j in 0..N {
            gravity[j] = -(axes[j].transpose() * composite[j] * a_g)[0];
        }
        ModelState {
            link_rotations: rotations,
            link_positions: positions,
            position,
            rotation,
            jacobian,
            jacobian_dot,
            mass_matrix,
            coriolis_matrix,
            gravity,
            flange_velocity: Vector6::new(pdot_e.x, pdot_e.y, pdot_e.z, w_e.x, w_e.y, w_e.z),
        }
    }

    /// Recursive Newton-Euler inverse dynamics: tau = M qdd + C qd + G.
    pub fn inverse_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let (rotations, positions) = self.link_frames(q);
        let g = self.params.gravity;
        // Gravity as a base acceleration of -g.
        let mut a = Vector6::new(0.0, 0.0, 0.0, -g.x, -g.y, -g.z);
        let mut v = Vector6::zeros();
        let mut axes = [Vector6::zeros(); 7];
        let mut forces = [Vector6::zeros(); 7];
        for k in 0..7 {
            let z = rotations[k].column(2).into_owned();
            let lin = positions[k].cross(&z);
            axes[k] = Vector6::new(z.x, z.y, z.z, lin.x, lin.y, lin.z);
            if k < N {
                v += axes[k] * qd[k];
                a += axes[k] * qdd[k] + crm(&v) * axes[k] * qd[k];
            }
            let link = &self.params.links[k];
            let c = positions[k] + rotations[k] * link.com;
            let ic = rotations[k] * link.inertia * rotations[k].transpose();
            let inertia = spatial_inertia(link.mass, &c, &ic);
            forces[k] = inertia * a + crf(&v) * (inertia * v);
        }
        let mut tau = SVector::<f64, N>::zeros();
        let mut f = Vector6::zeros();
        for k in (0..7).rev() {
            f += forces[k];
            if k < N {
                tau[k] = axes[k].dot(&f);
            }
        }
        tau
    }
}
