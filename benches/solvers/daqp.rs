//! DAQP (a dual active-set solver, C, vendored in third_party/daqp) needs
//! the condensed QP: the states eliminated through the dynamics, the inputs
//! alone as variables. The condensing is ours, in Rust.

// indexed loops, as in the formulas they implement
#![allow(clippy::needless_range_loop)]

use crate::common::{best_of_three_us, instances, spec};
use pvi_codegen::verify::{self, GeneratedSolver, Instance};
use pvi_codegen::Problem;
use pvi_stats::Summary;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// out = (Q B)' from b = B' (NU rows of NX), Q symmetric NX x NX.
fn times_q(q: &[f64], b: &[f64], out: &mut [f64], nx: usize) {
    for (row, out_row) in b.chunks(nx).zip(out.chunks_mut(nx)) {
        for r in 0..nx {
            out_row[r] = dot(&q[r * nx..(r + 1) * nx], row);
        }
    }
}

/// The condensed QP of one instance (pvi-math.md section 4, (49)-(62)),
/// in buffers allocated once: min ½ u'Hu + f'u + constant subject to
/// A u <= b, with u = (u_0, .., u_{N-1}). With x_k = x_free_k +
/// sum_{i<k} S_ki u_i and e_k = x_free_k - xr_k:
/// H = 2 (S' Qbar S + Rbar), f = 2 (S' Qbar e - Rbar ur), rows A_k S_k.
/// Matrices are copied flat first and S_ki is kept transposed (NU x NX),
/// so that every inner product runs over contiguous memory.
pub struct Condenser {
    n: usize,
    nx: usize,
    nu: usize,
    nc: usize,
    /// Phi_k, Gamma_k' (row-major), Q_k (k = 1..N), R, A_k.
    phi: Vec<f64>,
    gamma_t: Vec<f64>,
    q: Vec<f64>,
    r: Vec<f64>,
    a_rows: Vec<f64>,
    /// S_ki' at [((k - 1) * N + i) * NU * NX], i < k; and (Q_k S_ki)'.
    s_t: Vec<f64>,
    qs_t: Vec<f64>,
    /// Time-invariant families: G_d', (Q G_d)', (Q_N G_d)', d = 0..N-1.
    g_t: Vec<f64>,
    qg_t: Vec<f64>,
    qng_t: Vec<f64>,
    /// e_k = x_free_k - xr_k, k = 1..N.
    e: Vec<f64>,
    pub h: Vec<f64>,
    pub f: Vec<f64>,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub lower: Vec<f64>,
    pub constant: f64,
}

impl Condenser {
    /// Buffers for `p`'s family (no input bounds, no soft rows).
    pub fn new(p: &Problem) -> Condenser {
        let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
        assert!(p.input_bounds.is_none() && p.soft_rows.is_none());
        let dynamics = if p.time_varying { n } else { 1 };
        let mut q = Vec::with_capacity(n * nx * nx);
        for k in 1..=n {
            q.extend(p.weight_of_state(k).iter().flatten());
        }
        Condenser {
            n,
            nx,
            nu,
            nc,
            phi: vec![0.0; dynamics * nx * nx],
            gamma_t: vec![0.0; dynamics * nu * nx],
            q,
            r: p.input_weight.iter().flatten().copied().collect(),
            a_rows: vec![0.0; p.num_constraint_matrices() * nc * nx],
            s_t: vec![0.0; n * n * nx * nu],
            qs_t: vec![0.0; n * n * nx * nu],
            g_t: vec![0.0; n * nx * nu],
            qg_t: vec![0.0; n * nx * nu],
            qng_t: vec![0.0; n * nx * nu],
            e: vec![0.0; n * nx],
            h: vec![0.0; n * nu * n * nu],
            f: vec![0.0; n * nu],
            a: vec![0.0; n * nc * n * nu],
            b: vec![0.0; n * nc],
            lower: vec![-1e30; n * nc],
            constant: 0.0,
        }
    }

    /// Fills H, f, A, b and the constant for `inst` (no allocation).
    pub fn condense(&mut self, p: &Problem, inst: &Instance) {
        let (n, nx, nu, nc) = (self.n, self.nx, self.nu, self.nc);
        let (block, nv) = (nx * nu, n * nu);
        for (k, (phi, gamma)) in inst.phi.iter().zip(&inst.gamma).enumerate() {
            for r in 0..nx {
                self.phi[(k * nx + r) * nx..(k * nx + r + 1) * nx].copy_from_slice(&phi[r]);
                for c in 0..nu {
                    self.gamma_t[(k * nu + c) * nx + r] = gamma[r][c];
                }
            }
        }
        for (k, ak) in inst.a.iter().enumerate() {
            for r in 0..nc {
                self.a_rows[(k * nc + r) * nx..(k * nc + r + 1) * nx].copy_from_slice(&ak[r]);
            }
        }
        let at = |k: usize, i: usize| ((k - 1) * n + i) * block;
        let dynamics = |k: usize| if p.time_varying { k } else { 0 };
        // Free response x_free_k, e_k = x_free_k - xr_k, constant = sum e_k' Q_k e_k.
        let mut x = [0.0f64; 64];
        x[..nx].copy_from_slice(&inst.x0);
        self.constant = 0.0;
        for k in 1..=n {
            let phi = &self.phi[dynamics(k - 1) * nx * nx..][..nx * nx];
            let mut next = [0.0f64; 64];
            for r in 0..nx {
                let offset = if p.affine { inst.c[k - 1][r] } else { 0.0 };
                next[r] = offset + dot(&phi[r * nx..(r + 1) * nx], &x[..nx]);
            }
            x = next;
            let q = &self.q[(k - 1) * nx * nx..k * nx * nx];
            for r in 0..nx {
                self.e[(k - 1) * nx + r] = x[r] - inst.x_ref[k - 1][r];
            }
            let e = &self.e[(k - 1) * nx..k * nx];
            for r in 0..nx {
                self.constant += e[r] * dot(&q[r * nx..(r + 1) * nx], e);
            }
        }
        if p.time_varying {
            self.hessian_time_varying();
        } else {
            self.hessian_time_invariant();
        }
        // f_i = 2 (sum_{k > i} (Q_k S_ki)' e_k - R ur_i); constant += ur' R ur.
        for i in 0..n {
            let ur = &inst.u_ref[i];
            for a in 0..nu {
                let mut v = 0.0;
                for k in i + 1..=n {
                    let o = at(k, i) + a * nx;
                    v += dot(&self.qs_t[o..o + nx], &self.e[(k - 1) * nx..k * nx]);
                }
                let r_ur = dot(&self.r[a * nu..(a + 1) * nu], ur);
                self.constant += ur[a] * r_ur;
                self.f[i * nu + a] = 2.0 * (v - r_ur);
            }
        }
        // A_k x_k <= b_k: A_k S_ki u_i <= b_k - A_k (xr_k + e_k).
        for k in 1..=n {
            let stored = if p.per_stage_constraints { k - 1 } else { 0 };
            for r in 0..nc {
                let ak = &self.a_rows[(stored * nc + r) * nx..(stored * nc + r + 1) * nx];
                let row = (k - 1) * nc + r;
                let mut v = inst.b[k - 1][r];
                for m in 0..nx {
                    v -= ak[m] * (inst.x_ref[k - 1][m] + self.e[(k - 1) * nx + m]);
                }
                self.b[row] = v;
                let out = &mut self.a[row * nv..(row + 1) * nv];
                for i in 0..n {
                    for c in 0..nu {
                        out[i * nu + c] = if i < k {
                            let o = at(k, i) + c * nx;
                            dot(ak, &self.s_t[o..o + nx])
                        } else {
                            0.0
                        };
                    }
                }
            }
        }
    }

    /// S, (Q S)' and H of a time-varying family (Phi_k, Gamma_k per stage).
    fn hessian_time_varying(&mut self) {
        let (n, nx, nu) = (self.n, self.nx, self.nu);
        let (block, nv) = (nx * nu, n * nu);
        let at = |k: usize, i: usize| ((k - 1) * n + i) * block;
        // S_{i+1,i} = Gamma_i, S_{k+1,i} = Phi_k S_ki (rows of S' are columns of S).
        for i in 0..n {
            let g = i * block;
            let o = at(i + 1, i);
            self.s_t[o..o + block].copy_from_slice(&self.gamma_t[g..g + block]);
            for k in i + 1..n {
                let phi = &self.phi[k * nx * nx..(k + 1) * nx * nx];
                let (from, to) = (at(k, i), at(k + 1, i));
                for c in 0..nu {
                    for r in 0..nx {
                        let v = dot(
                            &phi[r * nx..(r + 1) * nx],
                            &self.s_t[from + c * nx..from + (c + 1) * nx],
                        );
                        self.s_t[to + c * nx + r] = v;
                    }
                }
            }
        }
        for k in 1..=n {
            let q = &self.q[(k - 1) * nx * nx..k * nx * nx];
            for i in 0..k {
                let o = at(k, i);
                times_q(q, &self.s_t[o..o + block], &mut self.qs_t[o..o + block], nx);
            }
        }
        // H_il = 2 (sum_{k > max(i, l)} S_ki' Q_k S_kl + R [i = l]), symmetric.
        for i in 0..n {
            for l in i..n {
                for a in 0..nu {
                    for c in 0..nu {
                        let mut v = if i == l { self.r[a * nu + c] } else { 0.0 };
                        for k in l + 1..=n {
                            let (si, ql) = (at(k, i) + a * nx, at(k, l) + c * nx);
                            v += dot(&self.s_t[si..si + nx], &self.qs_t[ql..ql + nx]);
                        }
                        self.h[(i * nu + a) * nv + l * nu + c] = 2.0 * v;
                        self.h[(l * nu + c) * nv + i * nu + a] = 2.0 * v;
                    }
                }
            }
        }
    }

    /// S, (Q S)' and H of a time-invariant family: S is block Toeplitz.
    fn hessian_time_invariant(&mut self) {
        let (n, nx, nu) = (self.n, self.nx, self.nu);
        let (block, nv) = (nx * nu, n * nu);
        let at = |k: usize, i: usize| ((k - 1) * n + i) * block;
        // Time-invariant: S_ki = G_{k-1-i} with G_d = Phi^d Gamma, so S is
        // block Toeplitz. G_d', (Q G_d)' and (Q_N G_d)' for d = 0..N-1.
        let (q, q_n) = (&self.q[..nx * nx], &self.q[(n - 1) * nx * nx..]);
        self.g_t[..block].copy_from_slice(&self.gamma_t[..block]);
        for d in 0..n {
            if d > 0 {
                let (done, next) = self.g_t.split_at_mut(d * block);
                let prev = &done[(d - 1) * block..];
                for c in 0..nu {
                    for r in 0..nx {
                        next[c * nx + r] =
                            dot(&self.phi[r * nx..(r + 1) * nx], &prev[c * nx..(c + 1) * nx]);
                    }
                }
            }
            let g = &self.g_t[d * block..(d + 1) * block];
            times_q(q, g, &mut self.qg_t[d * block..(d + 1) * block], nx);
            times_q(q_n, g, &mut self.qng_t[d * block..(d + 1) * block], nx);
        }
        for k in 1..=n {
            let qg = if k == n { &self.qng_t } else { &self.qg_t };
            for i in 0..k {
                let (o, d) = (at(k, i), (k - 1 - i) * block);
                self.s_t[o..o + block].copy_from_slice(&self.g_t[d..d + block]);
                self.qs_t[o..o + block].copy_from_slice(&qg[d..d + block]);
            }
        }
        // H_{i,i+d} = 2 (T_d(N-2-i-d) + G_{N-1-i}' Q_N G_{N-1-i-d} + R [d = 0]),
        // with the partial sums T_d(m) = sum_{t <= m} G_{t+d}' Q G_t.
        for d in 0..n {
            let mut t_sum = [0.0f64; 64];
            for i in (0..n - d).rev() {
                let l = i + d;
                let m = n - 1 - l; // T_d(m - 1) holds t < m
                for a in 0..nu {
                    for c in 0..nu {
                        if m >= 1 {
                            let (ga, qc) = ((m - 1 + d) * block + a * nx, (m - 1) * block + c * nx);
                            t_sum[a * nu + c] +=
                                dot(&self.g_t[ga..ga + nx], &self.qg_t[qc..qc + nx]);
                        }
                        let (ga, qc) = ((n - 1 - i) * block + a * nx, (n - 1 - l) * block + c * nx);
                        let mut v = t_sum[a * nu + c]
                            + dot(&self.g_t[ga..ga + nx], &self.qng_t[qc..qc + nx]);
                        if d == 0 {
                            v += self.r[a * nu + c];
                        }
                        self.h[(i * nu + a) * nv + l * nu + c] = 2.0 * v;
                        self.h[(l * nu + c) * nv + i * nu + a] = 2.0 * v;
                    }
                }
            }
        }
    }
}

/// DAQP on the condensed QP beside the generated solver: the condensing
/// (ours, in Rust), then DAQP as an MPC loop uses it (one workspace; per
/// solve `daqp_update_ldp`, the Cholesky of H and the least-distance
/// transform, then a cold solve), both by DAQP's own clock; and how close
/// its objective comes to Clarabel's.
pub fn daqp_family(name: &str, solver: &mut dyn GeneratedSolver, count: usize) {
    let p = spec(name);
    let insts = instances(&p, count, 77_000);
    let mut cd = Condenser::new(&p);
    cd.condense(&p, &insts[0]);
    let mut model = pvi_daqp::Model::new(cd.f.len(), &cd.h, &cd.f, &cd.a, &cd.b, &cd.lower)
        .expect("DAQP sets up the family");
    let (mut ours, mut condense, mut solve, mut update_solve, mut total, mut errors) = (
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let (mut compared, mut failed, mut iterations) = (0, 0, 0);
    for inst in &insts {
        let reference = verify::reference_solve(&p, inst);
        if reference.status != Some(verify::Status::Solved) {
            continue;
        }
        compared += 1;
        let condense_us = best_of_three_us(|| cd.condense(&p, inst));
        let out = (0..3)
            .map(|_| model.update_solve(&cd.h, &cd.f, &cd.a, &cd.b, &cd.lower))
            .min_by(|x, y| {
                (x.update_seconds + x.solve_seconds)
                    .total_cmp(&(y.update_seconds + y.solve_seconds))
            })
            .expect("three solves");
        if !out.optimal() {
            failed += 1;
            continue;
        }
        iterations = iterations.max(out.iterations);
        let objective = out.fval + cd.constant;
        errors.push((objective - reference.objective).abs() / reference.objective.abs().max(1.0));
        condense.push(condense_us);
        solve.push(out.solve_seconds * 1e6);
        update_solve.push((out.update_seconds + out.solve_seconds) * 1e6);
        total.push(condense_us + (out.update_seconds + out.solve_seconds) * 1e6);
        ours.push(
            (0..3)
                .map(|_| solver.solve_timed(inst).1)
                .fold(f64::INFINITY, f64::min),
        );
    }
    let [o, c, sv, us, t, e] =
        [&ours, &condense, &solve, &update_solve, &total, &errors].map(|v| Summary::of(v));
    println!(
        "| {name} | {:.1} / {:.1} | {:.1} / {:.1} | {:.1} / {:.1} | {:.1} / {:.1} | {:.1} / {:.1} | {:.2}x | {:.2}x | {:.1e} / {:.1e} | {iterations} | {failed} / {compared} |",
        o.median,
        o.p99,
        c.median,
        c.p99,
        sv.median,
        sv.p99,
        us.median,
        us.p99,
        t.median,
        t.p99,
        us.median / o.median,
        t.median / o.median,
        e.median,
        e.max
    );
}
