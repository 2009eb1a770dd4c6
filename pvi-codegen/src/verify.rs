//! Equivalence checking against Clarabel: one instance generator, one
//! reference solve, one comparison, shared by the project's tests, the
//! benches and downstream test suites (feature `verify`).
//!
//! A generated module is adapted to [`GeneratedSolver`] with
//! [`adapt_solver!`](crate::adapt_solver); [`Instance`] is the parameter set
//! in the contract's layout, with dense `Vec`s.

use crate::ir::{Matrix, Problem};
pub use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};

/// One parameter set of a QP family, in the layout of the generated `Params`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Instance {
    /// Phi_k, k = 0..num_dynamics (one unless time-varying).
    pub phi: Vec<Matrix>,
    /// Gamma_k.
    pub gamma: Vec<Matrix>,
    /// c_j, j = 0..N-1 (empty unless affine).
    pub c: Vec<Vec<f64>>,
    pub x0: Vec<f64>,
    /// `x_ref[j - 1]` is xr_j.
    pub x_ref: Vec<Vec<f64>>,
    /// `u_ref[j]` is ur_j.
    pub u_ref: Vec<Vec<f64>>,
    /// A_k (NC rows of NX), one unless per stage.
    pub a: Vec<Matrix>,
    /// `b[j - 1]` is b_j.
    pub b: Vec<Vec<f64>>,
}

/// How a solve ended, in terms common to every generated module and Clarabel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Solved,
    MaxIterations,
    Infeasible,
    InvalidInput,
    /// A reference outcome the generated solver has no name for.
    Other,
}

/// A solution in the contract's layout.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    pub status: Option<Status>,
    pub u: Vec<Vec<f64>>,
    pub x: Vec<Vec<f64>>,
    pub y: Vec<Vec<f64>>,
    pub objective: f64,
    pub iterations: u32,
}

/// A generated solver behind a common, allocating interface (for tests and tools).
pub trait GeneratedSolver {
    fn solve_instance(&mut self, inst: &Instance) -> Outcome {
        self.solve_timed(inst).0
    }
    /// The outcome and the time of `Solver::solve` alone (us), parameters copied before.
    fn solve_timed(&mut self, inst: &Instance) -> (Outcome, f64);
}

/// Implements [`GeneratedSolver`] for a new type wrapping a generated module's `Solver`.
///
/// ```ignore
/// pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);
/// let mut s = PandaPvi::new();
/// ```
#[macro_export]
macro_rules! adapt_solver {
    ($name:ident, $($m:ident)::+) => {
        pub struct $name(::std::boxed::Box<$($m)::+::Solver>, ::std::boxed::Box<$($m)::+::Params>);
        impl $name {
            pub fn new() -> Self {
                $name(::std::boxed::Box::new($($m)::+::Solver::new()), ::std::boxed::Box::new(Default::default()))
            }
            /// Copies an instance into the module's `Params`.
            pub fn params(&mut self, inst: &$crate::verify::Instance) -> &$($m)::+::Params {
                use $($m)::+ as m;
                let p = &mut *self.1;
                for (k, phi) in inst.phi.iter().enumerate() {
                    let dst = p.stage_phi_mut(k);
                    for r in 0..m::NX { for c in 0..m::NX { dst[r][c] = phi[r][c]; } }
                }
                for (k, gamma) in inst.gamma.iter().enumerate() {
                    let dst = p.stage_gamma_mut(k);
                    for r in 0..m::NX { for c in 0..m::NU { dst[r][c] = gamma[r][c]; } }
                }
                for (k, c) in inst.c.iter().enumerate() {
                    if let Some(dst) = p.stage_offset_mut(k) { dst.copy_from_slice(c); }
                }
                p.x0.copy_from_slice(&inst.x0);
                for j in 0..m::N {
                    p.x_ref[j].copy_from_slice(&inst.x_ref[j]);
                    p.u_ref[j].copy_from_slice(&inst.u_ref[j]);
                }
                for (k, a) in inst.a.iter().enumerate() {
                    if let Some(dst) = p.stage_constraint_mut(k) {
                        for i in 0..m::NC { dst[i].copy_from_slice(&a[i]); }
                    }
                }
                for (k, b) in inst.b.iter().enumerate() {
                    if let Some(dst) = p.stage_rhs_mut(k) { dst.copy_from_slice(b); }
                }
                &*self.1
            }
            /// The wrapped solver, for direct (allocation-free) use.
            pub fn solver(&mut self) -> &mut $($m)::+::Solver { &mut self.0 }
        }
        impl $crate::verify::GeneratedSolver for $name {
            fn solve_timed(&mut self, inst: &$crate::verify::Instance) -> ($crate::verify::Outcome, f64) {
                use $($m)::+ as m;
                self.params(inst);
                let start = ::std::time::Instant::now();
                let sol = self.0.solve(&self.1);
                let elapsed = start.elapsed().as_secs_f64() * 1e6;
                let status = match sol.info.status {
                    m::Status::Solved => $crate::verify::Status::Solved,
                    m::Status::MaxIterations => $crate::verify::Status::MaxIterations,
                    m::Status::Infeasible => $crate::verify::Status::Infeasible,
                    m::Status::InvalidInput => $crate::verify::Status::InvalidInput,
                };
                ($crate::verify::Outcome {
                    status: Some(status),
                    u: sol.u.iter().map(|v| v.to_vec()).collect(),
                    x: sol.x.iter().map(|v| v.to_vec()).collect(),
                    y: sol.y.iter().map(|v| v.to_vec()).collect(),
                    objective: sol.objective,
                    iterations: sol.info.iterations,
                }, elapsed)
            }
        }
    };
}

// ---------------------------------------------------------------------------
// Random numbers: a seeded xoshiro256** (no dependency, same stream everywhere).

/// Seeded pseudo-random numbers.
#[derive(Clone, Debug)]
pub struct Rng([u64; 4]);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng([next(), next(), next(), next()])
    }

    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.0;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.uniform() * n as f64) as usize % n.max(1)
    }
}

// ---------------------------------------------------------------------------
// Dense helpers.

fn zeros(r: usize, c: usize) -> Matrix {
    vec![vec![0.0; c]; r]
}

fn matmul(a: &Matrix, b: &Matrix) -> Matrix {
    let (n, m, k) = (a.len(), b[0].len(), b.len());
    let mut out = zeros(n, m);
    for i in 0..n {
        for l in 0..k {
            let v = a[i][l];
            if v != 0.0 {
                for j in 0..m {
                    out[i][j] += v * b[l][j];
                }
            }
        }
    }
    out
}

fn matvec(a: &Matrix, x: &[f64]) -> Vec<f64> {
    a.iter()
        .map(|r| r.iter().zip(x).map(|(p, q)| p * q).sum())
        .collect()
}

fn dotv(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p * q).sum()
}

/// expm(M) by scaling and squaring with a degree-18 Taylor series (||M / 2^s|| <= 1/2).
pub fn expm(m: &Matrix) -> Matrix {
    let n = m.len();
    let norm = m
        .iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut s = 0;
    while norm / 2f64.powi(s) > 0.5 {
        s += 1;
    }
    let scale = 2f64.powi(-s);
    let a: Matrix = m
        .iter()
        .map(|r| r.iter().map(|v| v * scale).collect())
        .collect();
    let mut result = zeros(n, n);
    let mut term = zeros(n, n);
    for i in 0..n {
        result[i][i] = 1.0;
        term[i][i] = 1.0;
    }
    for k in 1..=18 {
        term = matmul(&term, &a);
        for row in term.iter_mut() {
            for v in row.iter_mut() {
                *v /= k as f64;
            }
        }
        for i in 0..n {
            for j in 0..n {
                result[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        result = matmul(&result, &result);
    }
    result
}

/// Zero-order hold of x' = A x + B u over `ts`: (Phi, Gamma) from one
/// exponential of [[A, B], [0, 0]] ts (pvi-math.md (41)-(42)).
pub fn zero_order_hold(a: &Matrix, b: &Matrix, ts: f64) -> (Matrix, Matrix) {
    let (nx, nu) = (a.len(), b[0].len());
    let mut m = zeros(nx + nu, nx + nu);
    for i in 0..nx {
        for j in 0..nx {
            m[i][j] = a[i][j] * ts;
        }
        for j in 0..nu {
            m[i][nx + j] = b[i][j] * ts;
        }
    }
    let e = expm(&m);
    let phi = (0..nx).map(|i| e[i][..nx].to_vec()).collect();
    let gamma = (0..nx).map(|i| e[i][nx..].to_vec()).collect();
    (phi, gamma)
}

/// A random symmetric positive definite matrix with eigenvalues in [lo, hi]:
/// V diag(e) V' with V from Gram-Schmidt on a Gaussian matrix.
pub fn random_spd(rng: &mut Rng, n: usize, lo: f64, hi: f64) -> Matrix {
    let mut v: Matrix = (0..n)
        .map(|_| (0..n).map(|_| rng.normal()).collect())
        .collect();
    for i in 0..n {
        for k in 0..i {
            let d = dotv(&v[i], &v[k]);
            let vk = v[k].clone();
            for (x, y) in v[i].iter_mut().zip(&vk) {
                *x -= d * y;
            }
        }
        let nrm = dotv(&v[i], &v[i]).sqrt();
        for x in v[i].iter_mut() {
            *x /= nrm;
        }
    }
    let e: Vec<f64> = (0..n).map(|_| rng.range(lo, hi)).collect();
    let mut out = zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            out[i][j] = (0..n).map(|k| v[k][i] * e[k] * v[k][j]).sum();
        }
    }
    out
}

fn inverse(m: &Matrix) -> Matrix {
    let n = m.len();
    let mut a: Matrix = m
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut row = r.clone();
            row.extend((0..n).map(|j| f64::from(u8::from(i == j))));
            row
        })
        .collect();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
            .expect("rows");
        a.swap(c, p);
        let d = a[c][c];
        for v in a[c].iter_mut() {
            *v /= d;
        }
        for r in 0..n {
            if r != c {
                let f = a[r][c];
                let pivot_row = a[c].clone();
                for (x, y) in a[r].iter_mut().zip(&pivot_row) {
                    *x -= f * y;
                }
            }
        }
    }
    a.into_iter().map(|r| r[n..].to_vec()).collect()
}

// ---------------------------------------------------------------------------
// Instances.

/// Which constraint rows an instance makes active at the reference optimum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activity {
    /// No row cuts the unconstrained optimum.
    None,
    /// Rows cut it at a random subset of stages.
    Some,
    /// Every row of every stage cuts it.
    All,
    /// A stage-1 row that no input within the bounds can satisfy.
    Infeasible,
    /// One parameter is NaN or infinite.
    NonFinite,
}

/// The instance mix of the equivalence suite: mostly feasible with 0, some and
/// all stages active, plus infeasible (when the family has input bounds) and
/// non-finite ones.
/// None, Some, All, None, ...: the finite, feasible mix the timing runs use.
pub fn feasible_activity(index: usize) -> Activity {
    [Activity::None, Activity::Some, Activity::All][index % 3]
}

pub fn activity_for(p: &Problem, index: usize) -> Activity {
    let infeasible_possible = p.input_bounds.is_some() && p.state_rows > 0;
    match index % 10 {
        0..=2 => Activity::None,
        3..=6 => Activity::Some,
        7 => Activity::All,
        8 if infeasible_possible => Activity::Infeasible,
        8 => Activity::Some,
        _ => Activity::NonFinite,
    }
}

/// Dynamics of the family: the translational impedance model of
/// pvi-math.md section 1 when NX = 2 NU (positions and velocities), with a
/// random Cartesian inertia (eigenvalues 1 to 8 kg), stiffness 50-300 N/m,
/// D = 2 sqrt(K) and a small Coriolis-like term; otherwise a random stable
/// continuous system. Both discretised by zero-order hold over 0.1 s.
fn random_dynamics(p: &Problem, rng: &mut Rng) -> (Matrix, Matrix) {
    let (nx, nu) = (p.states, p.inputs);
    let ts = 0.1;
    let (a, b) = if nx == 2 * nu {
        let lambda = random_spd(rng, nu, 1.0, 8.0);
        let lambda_inv = inverse(&lambda);
        let k = rng.range(50.0, 300.0);
        let d = 2.0 * k.sqrt();
        let xi: Matrix = (0..nu)
            .map(|_| (0..nu).map(|_| 0.2 * rng.normal()).collect())
            .collect();
        let mut a = zeros(nx, nx);
        let mut b = zeros(nx, nu);
        for i in 0..nu {
            a[i][nu + i] = 1.0;
            for j in 0..nu {
                a[nu + i][j] = -lambda_inv[i][j] * k;
                a[nu + i][nu + j] = -(lambda_inv[i][j] * d + xi[i][j]);
                b[nu + i][j] = -lambda_inv[i][j];
            }
        }
        (a, b)
    } else {
        let mut a: Matrix = (0..nx)
            .map(|_| (0..nx).map(|_| 0.7 * rng.normal()).collect())
            .collect();
        for (i, row) in a.iter_mut().enumerate() {
            row[i] -= 1.0;
        }
        let b = (0..nx)
            .map(|_| (0..nu).map(|_| rng.normal()).collect())
            .collect();
        (a, b)
    };
    zero_order_hold(&a, &b, ts)
}

/// A seeded random instance of `p`'s family with the given activity.
/// Feasible instances are built around the optimum without state rows
/// (solved by Clarabel), so that rows cut it where `activity` says.
pub fn random_instance(p: &Problem, seed: u64, activity: Activity) -> Instance {
    let mut rng = Rng::new(seed);
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let mechanical = nx == 2 * nu;
    let (phi0, gamma0) = random_dynamics(p, &mut rng);
    let mut inst = Instance::default();
    for k in 0..p.num_dynamics() {
        if k == 0 {
            inst.phi.push(phi0.clone());
            inst.gamma.push(gamma0.clone());
        } else {
            let jitter = |m: &Matrix, rng: &mut Rng| -> Matrix {
                m.iter()
                    .map(|r| r.iter().map(|v| v * (1.0 + 0.1 * rng.normal())).collect())
                    .collect()
            };
            inst.phi.push(jitter(&phi0, &mut rng));
            inst.gamma.push(jitter(&gamma0, &mut rng));
        }
    }
    if p.affine {
        inst.c = (0..n)
            .map(|_| (0..nx).map(|_| 0.05 * rng.normal()).collect())
            .collect();
    }
    let (pos, vel, force) = if mechanical {
        (0.05, 0.1, 5.0)
    } else {
        (1.0, 1.0, 0.5)
    };
    inst.x0 = (0..nx)
        .map(|i| if i < nx / 2 { pos } else { vel } * rng.normal())
        .collect();
    if let Some(bounds) = &p.input_bounds {
        inst.u_ref = (0..n)
            .map(|_| {
                (0..nu)
                    .map(|i| 0.8 * rng.range(bounds.lower[i], bounds.upper[i]))
                    .collect()
            })
            .collect();
    } else {
        inst.u_ref = (0..n)
            .map(|_| (0..nu).map(|_| force * rng.normal()).collect())
            .collect();
    }
    // State reference: the nominal rollout, perturbed in half of the instances.
    let noisy = rng.uniform() < 0.5;
    let mut x = inst.x0.clone();
    for j in 0..n {
        let k = if p.time_varying { j } else { 0 };
        let mut next = matvec(&inst.phi[k], &x);
        let gu = matvec(&inst.gamma[k], &inst.u_ref[j]);
        for i in 0..nx {
            next[i] += gu[i] + if p.affine { inst.c[j][i] } else { 0.0 };
        }
        x = next;
        let r: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v + if noisy {
                    0.2 * if i < nx / 2 { pos } else { vel } * rng.normal()
                } else {
                    0.0
                }
            })
            .collect();
        inst.x_ref.push(r);
    }
    // Constraint rows: Panda-like barrier rows [n, n / gamma] with |n| = D_s, or Gaussian rows.
    for _ in 0..p.num_constraint_matrices() {
        let rows: Matrix = (0..nc)
            .map(|_| {
                if mechanical {
                    let dir: Vec<f64> = (0..nu).map(|_| rng.normal()).collect();
                    let len = dotv(&dir, &dir).sqrt();
                    let gamma = rng.range(1.0, 5.0);
                    let ds = 0.05;
                    let mut row: Vec<f64> = dir.iter().map(|v| ds * v / len).collect();
                    row.extend(dir.iter().map(|v| ds * v / len / gamma));
                    row
                } else {
                    (0..nx).map(|_| rng.normal()).collect()
                }
            })
            .collect();
        inst.a.push(rows);
    }
    inst.b = vec![vec![0.0; nc]; n];
    if nc == 0 {
        if activity == Activity::NonFinite {
            poison(&mut inst, &mut rng);
        }
        return inst;
    }
    // Place the rows relative to the optimum without them.
    let mut relaxed = inst.clone();
    for b in relaxed.b.iter_mut() {
        for v in b.iter_mut() {
            *v = 1e6;
        }
    }
    let free = reference_solve(p, &relaxed);
    for j in 1..=n {
        let k = if p.per_stage_constraints { j - 1 } else { 0 };
        let cut_stage = match activity {
            Activity::All => true,
            Activity::Some => rng.uniform() < 0.3,
            _ => false,
        };
        for i in 0..nc {
            let row = &inst.a[k][i];
            let value = dotv(row, &free.x[j - 1]);
            let scale =
                row.iter().map(|v| v.abs()).sum::<f64>() * if mechanical { pos } else { 1.0 };
            let cut = cut_stage && (i == 0 || rng.uniform() < 0.5 || activity == Activity::All);
            let margin = scale * rng.range(0.05, 0.5);
            inst.b[j - 1][i] = if cut { value - margin } else { value + margin };
        }
    }
    match activity {
        Activity::Infeasible => make_infeasible(p, &mut inst, &mut rng),
        Activity::NonFinite => poison(&mut inst, &mut rng),
        _ => {}
    }
    inst
}

/// b_1 below the smallest value a_1' x_1 takes over the input box.
fn make_infeasible(p: &Problem, inst: &mut Instance, rng: &mut Rng) {
    let Some(bounds) = &p.input_bounds else {
        return;
    };
    let row = inst.a[0][0].clone();
    let mut free = matvec(&inst.phi[0], &inst.x0);
    if p.affine {
        for (f, c) in free.iter_mut().zip(&inst.c[0]) {
            *f += c;
        }
    }
    let mut least = dotv(&row, &free);
    for u in 0..p.inputs {
        let g: f64 = (0..p.states).map(|r| row[r] * inst.gamma[0][r][u]).sum();
        least += (g * bounds.lower[u]).min(g * bounds.upper[u]);
    }
    let scale = row.iter().map(|v| v.abs()).sum::<f64>();
    inst.b[0][0] = least - scale * rng.range(0.01, 0.2);
}

/// Replace one parameter by NaN, +inf or -inf.
fn poison(inst: &mut Instance, rng: &mut Rng) {
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.below(3)];
    match rng.below(5) {
        0 => {
            let i = rng.below(inst.x0.len());
            inst.x0[i] = bad;
        }
        1 => {
            let r = rng.below(inst.phi[0].len());
            inst.phi[0][r][0] = bad;
        }
        2 => inst.gamma[0][0][0] = bad,
        3 => inst.u_ref[0][0] = bad,
        _ => {
            let j = rng.below(inst.x_ref.len());
            inst.x_ref[j][0] = bad;
        }
    }
}

// ---------------------------------------------------------------------------
// Reference solve.

/// One instance as a sparse QP: min ½ z'Pz + q'z + constant subject to
/// rows 0..equalities of A z = b and the rest A z <= b (P upper triangular).
/// Built from the problem's definition, independently of the generator, for
/// Clarabel here and for other reference solvers in the benches.
pub struct QpData {
    pub p: CscMatrix<f64>,
    pub q: Vec<f64>,
    pub a: CscMatrix<f64>,
    pub b: Vec<f64>,
    pub equalities: usize,
    pub constant: f64,
}

/// The QP of one instance (see [`QpData`]).
pub fn qp_data(p: &Problem, inst: &Instance) -> QpData {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let nz = p.num_primal();
    let mut q = vec![0.0; nz];
    let mut constant = 0.0;
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        let u0 = p.u_index(j);
        let x0 = p.x_index(j + 1);
        for (at, w, r) in [
            (u0, &p.input_weight, &inst.u_ref[j]),
            (x0, p.weight_of_state(j + 1), &inst.x_ref[j]),
        ] {
            let wr = matvec(w, r);
            constant += dotv(r, &wr);
            for a in 0..w.len() {
                q[at + a] = -2.0 * wr[a];
                for b in a..w.len() {
                    if w[a][b] != 0.0 {
                        pi.push(at + a);
                        pj.push(at + b);
                        pv.push(2.0 * w[a][b]);
                    }
                }
            }
        }
    }
    // Soft rows: rho_1 sigma + rho_2 sigma^2 on each slack.
    if let Some(soft) = &p.soft_rows {
        for j in 1..=n {
            for i in 0..nc {
                let at = p.slack_index(j, i);
                q[at] = soft.linear;
                pi.push(at);
                pj.push(at);
                pv.push(2.0 * soft.quadratic);
            }
        }
    }
    let pm = CscMatrix::new_from_triplets(nz, nz, pi, pj, pv);
    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut rhs = Vec::new();
    let mut row = 0;
    for j in 0..n {
        let k = if p.time_varying { j } else { 0 };
        for r in 0..nx {
            ai.push(row);
            aj.push(p.x_index(j + 1) + r);
            av.push(1.0);
            for c in 0..nu {
                ai.push(row);
                aj.push(p.u_index(j) + c);
                av.push(-inst.gamma[k][r][c]);
            }
            let mut d = if p.affine { inst.c[j][r] } else { 0.0 };
            if j == 0 {
                d += dotv(&inst.phi[k][r], &inst.x0);
            } else {
                for c in 0..nx {
                    ai.push(row);
                    aj.push(p.x_index(j) + c);
                    av.push(-inst.phi[k][r][c]);
                }
            }
            rhs.push(d);
            row += 1;
        }
    }
    let ne = row;
    for j in 1..=n {
        let k = if p.per_stage_constraints { j - 1 } else { 0 };
        for i in 0..nc {
            for c in 0..nx {
                ai.push(row);
                aj.push(p.x_index(j) + c);
                av.push(inst.a[k][i][c]);
            }
            if p.soft_rows.is_some() {
                ai.push(row);
                aj.push(p.slack_index(j, i));
                av.push(-1.0);
            }
            rhs.push(inst.b[j - 1][i]);
            row += 1;
        }
    }
    if let Some(bounds) = &p.input_bounds {
        for (sign, limit) in [(1.0, &bounds.upper), (-1.0, &bounds.lower)] {
            for j in 0..n {
                for i in 0..nu {
                    ai.push(row);
                    aj.push(p.u_index(j) + i);
                    av.push(sign);
                    rhs.push(sign * limit[i]);
                    row += 1;
                }
            }
        }
    }
    if p.soft_rows.is_some() {
        for j in 1..=n {
            for i in 0..nc {
                ai.push(row);
                aj.push(p.slack_index(j, i));
                av.push(-1.0);
                rhs.push(0.0);
                row += 1;
            }
        }
    }
    QpData {
        p: pm,
        q,
        a: CscMatrix::new_from_triplets(row, nz, ai, aj, av),
        b: rhs,
        equalities: ne,
        constant,
    }
}

/// The QP in Clarabel's form: [E; G] z + s = [d; h], s in {0}^NE x R+^NI.
pub fn prepare_reference(p: &Problem, inst: &Instance) -> Option<ReferenceQp> {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let QpData {
        p: pm,
        q,
        a: am,
        b: rhs,
        equalities: ne,
        constant,
    } = qp_data(p, inst);
    let ni = rhs.len() - ne;
    let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(ne)];
    if ni > 0 {
        cones.push(NonnegativeConeT(ni));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .tol_ktratio(1e-9)
        .max_iter(200)
        .build()
        .expect("valid settings");
    let solver = DefaultSolver::new(&pm, &q, &am, &rhs, &cones, settings).ok()?;
    Some(ReferenceQp {
        solver,
        constant,
        dims: (n, nx, nu, nc, ne),
        index: (0..n).map(|j| (p.u_index(j), p.x_index(j + 1))).collect(),
    })
}

/// Clarabel set up for one instance (for timing the solve alone).
pub struct ReferenceQp {
    solver: DefaultSolver<f64>,
    constant: f64,
    dims: (usize, usize, usize, usize, usize),
    index: Vec<(usize, usize)>,
}

impl ReferenceQp {
    /// Solves (again) and maps the result into the contract's layout.
    pub fn solve(&mut self) -> Outcome {
        let (n, nx, nu, nc, ne) = self.dims;
        self.solver.solve();
        let sol = &self.solver.solution;
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Status::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Status::Infeasible
            }
            SolverStatus::MaxIterations => Status::MaxIterations,
            _ => Status::Other,
        };
        Outcome {
            status: Some(status),
            u: self
                .index
                .iter()
                .map(|&(u, _)| sol.x[u..u + nu].to_vec())
                .collect(),
            x: self
                .index
                .iter()
                .map(|&(_, x)| sol.x[x..x + nx].to_vec())
                .collect(),
            y: (0..n)
                .map(|j| sol.z[ne + j * nc..ne + (j + 1) * nc].to_vec())
                .collect(),
            objective: sol.obj_val + self.constant,
            iterations: sol.iterations,
        }
    }
}

/// Clarabel's solution of one instance (setup and solve).
pub fn reference_solve(p: &Problem, inst: &Instance) -> Outcome {
    match prepare_reference(p, inst) {
        Some(mut qp) => qp.solve(),
        None => Outcome {
            status: Some(Status::InvalidInput),
            ..Outcome::default()
        },
    }
}

// ---------------------------------------------------------------------------
// Comparison.

/// Agreement bars (defaults: the equivalence suite's).
#[derive(Clone, Copy, Debug)]
pub struct Bars {
    /// |f - f_ref| <= objective * max(1, |f_ref|).
    pub objective: f64,
    /// ||(u, x) - (u, x)_ref||_inf <= solution * max(1, ||(u, x)_ref||_inf).
    pub solution: f64,
    /// |y - y_ref| <= multiplier * max(1, ||y_ref||_inf) on active rows.
    pub multiplier: f64,
}

impl Default for Bars {
    fn default() -> Self {
        Bars {
            objective: 1e-7,
            solution: 1e-5,
            multiplier: 1e-4,
        }
    }
}

/// The result of comparing one instance.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub ours: Status,
    pub reference: Status,
    pub objective_error: f64,
    pub solution_error: f64,
    pub multiplier_error: f64,
    pub iterations: u32,
    /// Why the instance disagrees, if it does.
    pub disagreement: Option<String>,
}

fn flat(v: &[Vec<f64>]) -> impl Iterator<Item = f64> + '_ {
    v.iter().flatten().copied()
}

/// Compare a generated solver's outcome with the reference on one instance.
/// `reference` is ignored for non-finite instances (InvalidInput is expected).
pub fn compare(
    activity: Activity,
    ours: &Outcome,
    reference: Option<&Outcome>,
    bars: &Bars,
) -> Comparison {
    let our_status = ours.status.unwrap_or(Status::Other);
    let mut c = Comparison {
        ours: our_status,
        reference: Status::Other,
        objective_error: 0.0,
        solution_error: 0.0,
        multiplier_error: 0.0,
        iterations: ours.iterations,
        disagreement: None,
    };
    if activity == Activity::NonFinite {
        c.reference = Status::InvalidInput;
        if our_status != Status::InvalidInput {
            c.disagreement = Some(format!(
                "non-finite parameter gave {our_status:?}, expected InvalidInput"
            ));
        }
        return c;
    }
    let Some(r) = reference else {
        c.disagreement = Some("no reference solution".into());
        return c;
    };
    c.reference = r.status.unwrap_or(Status::Other);
    if c.reference != our_status {
        c.disagreement = Some(format!(
            "status {our_status:?}, reference {:?}",
            c.reference
        ));
        return c;
    }
    if our_status != Status::Solved {
        return c;
    }
    c.objective_error = (ours.objective - r.objective).abs() / r.objective.abs().max(1.0);
    let scale = flat(&r.u)
        .chain(flat(&r.x))
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1.0);
    c.solution_error = flat(&ours.u)
        .chain(flat(&ours.x))
        .zip(flat(&r.u).chain(flat(&r.x)))
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    let yscale = flat(&r.y).fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
    c.multiplier_error = flat(&ours.y)
        .zip(flat(&r.y))
        .filter(|(_, b)| *b > 1e-6 * yscale)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / yscale;
    let nan =
        !ours.objective.is_finite() || flat(&ours.u).chain(flat(&ours.x)).any(|v| !v.is_finite());
    if nan {
        c.disagreement = Some("non-finite value in a Solved solution".into());
    } else if c.objective_error > bars.objective {
        c.disagreement = Some(format!(
            "objective differs by {:.2e} (relative)",
            c.objective_error
        ));
    } else if c.solution_error > bars.solution {
        c.disagreement = Some(format!(
            "solution differs by {:.2e} (relative)",
            c.solution_error
        ));
    } else if c.multiplier_error > bars.multiplier {
        c.disagreement = Some(format!(
            "multipliers differ by {:.2e} (relative)",
            c.multiplier_error
        ));
    }
    c
}

/// Aggregate of a run over many instances.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub instances: usize,
    pub agreed: usize,
    pub worst_objective: f64,
    pub worst_solution: f64,
    pub worst_multiplier: f64,
    pub max_iterations_solved: u32,
    /// iterations -> count, over instances solved by both.
    pub iteration_histogram: std::collections::BTreeMap<u32, usize>,
    /// (our status, reference status) -> count.
    pub statuses: std::collections::BTreeMap<String, usize>,
    /// (instance index, reason) of the first disagreements (at most 20).
    pub disagreements: Vec<(usize, String)>,
    /// Disagreements where the generated solver hit its iteration bound
    /// (a clearly reported failure, not a wrong answer).
    pub stalled: usize,
    /// Generated solver time per instance (us, `solve` alone).
    pub ours_us: Vec<f64>,
    /// Clarabel setup + solve time per instance (us).
    pub reference_us: Vec<f64>,
}

impl Report {
    pub fn add(&mut self, index: usize, c: &Comparison) {
        self.instances += 1;
        *self
            .statuses
            .entry(format!("{:?}/{:?}", c.ours, c.reference))
            .or_default() += 1;
        match &c.disagreement {
            None => self.agreed += 1,
            Some(reason) => {
                if c.ours == Status::MaxIterations {
                    self.stalled += 1;
                }
                if self.disagreements.len() < 20 {
                    self.disagreements.push((index, reason.clone()));
                }
            }
        }
        if c.ours == Status::Solved && c.reference == Status::Solved {
            self.worst_objective = self.worst_objective.max(c.objective_error);
            self.worst_solution = self.worst_solution.max(c.solution_error);
            self.worst_multiplier = self.worst_multiplier.max(c.multiplier_error);
            self.max_iterations_solved = self.max_iterations_solved.max(c.iterations);
            *self.iteration_histogram.entry(c.iterations).or_default() += 1;
        }
    }

    pub fn all_agree(&self) -> bool {
        self.agreed == self.instances
    }

    /// Disagreements other than hitting the iteration bound: a wrong status,
    /// an inaccurate solution, a NaN.
    pub fn wrong_answers(&self) -> usize {
        self.instances - self.agreed - self.stalled
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "instances agreed: {} / {} ({} stalled at the iteration bound, {} wrong answers)",
            self.agreed,
            self.instances,
            self.stalled,
            self.wrong_answers()
        )?;
        writeln!(
            f,
            "worst relative differences: objective {:.2e}, solution {:.2e}, multipliers {:.2e}",
            self.worst_objective, self.worst_solution, self.worst_multiplier
        )?;
        let statuses: Vec<String> = self
            .statuses
            .iter()
            .map(|(k, v)| format!("{k}: {v}"))
            .collect();
        writeln!(f, "statuses (ours/reference): {}", statuses.join(", "))?;
        let hist: Vec<String> = self
            .iteration_histogram
            .iter()
            .map(|(k, v)| format!("{k}: {v}"))
            .collect();
        writeln!(
            f,
            "iterations (solved): max {}; histogram {}",
            self.max_iterations_solved,
            hist.join(", ")
        )?;
        let (ours, reference) = (median(&self.ours_us), median(&self.reference_us));
        writeln!(
            f,
            "median time per instance: generated {ours:.1} us, Clarabel (setup + solve) {reference:.1} us, ratio {:.1}",
            reference / ours
        )?;
        if let Some((i, reason)) = self.disagreements.first() {
            writeln!(f, "first disagreeing instance: {i} ({reason})")?;
        }
        for (i, reason) in &self.disagreements {
            writeln!(f, "  instance {i}: {reason}")?;
        }
        Ok(())
    }
}

/// Runs `count` seeded instances of `p`'s family through `solver` and Clarabel.
/// Instance `i` uses seed `seed + i` and [`activity_for`]`(p, i)`.
pub fn run(
    p: &Problem,
    solver: &mut dyn GeneratedSolver,
    count: usize,
    seed: u64,
    bars: &Bars,
) -> Report {
    let instances = (0..count).map(|i| {
        let activity = activity_for(p, i);
        (
            activity,
            random_instance(p, seed.wrapping_add(i as u64), activity),
        )
    });
    run_instances(p, solver, instances, bars, &mut |_, _| {})
}

/// Runs the given (activity, instance) pairs through `solver` and Clarabel;
/// `progress(done, report)` is called after each.
pub fn run_instances(
    p: &Problem,
    solver: &mut dyn GeneratedSolver,
    instances: impl Iterator<Item = (Activity, Instance)>,
    bars: &Bars,
    progress: &mut dyn FnMut(usize, &Report),
) -> Report {
    let mut report = Report::default();
    for (i, (activity, inst)) in instances.enumerate() {
        let (ours, us) = solver.solve_timed(&inst);
        report.ours_us.push(us);
        let reference = (activity != Activity::NonFinite).then(|| {
            let start = std::time::Instant::now();
            let r = reference_solve(p, &inst);
            report
                .reference_us
                .push(start.elapsed().as_secs_f64() * 1e6);
            r
        });
        let c = compare(activity, &ours, reference.as_ref(), bars);
        report.add(i, &c);
        progress(i + 1, &report);
    }
    report
}

/// The median of `v` (NaN when empty).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

// ---------------------------------------------------------------------------
// User instances: a JSON list of parameter sets in the layout of `Params`.

fn json_number(x: &serde_json::Value) -> Result<f64, String> {
    match x {
        serde_json::Value::Number(n) => n.as_f64().ok_or_else(|| "not a number".to_owned()),
        // JSON has no NaN: "NaN", "inf" and "-inf" are accepted as strings.
        serde_json::Value::String(t) => t
            .parse::<f64>()
            .map_err(|_| format!("\"{t}\" is not a number")),
        other => Err(format!("expected a number, found {other}")),
    }
}

fn json_vector(v: &serde_json::Value, len: usize) -> Result<Vec<f64>, String> {
    let items = v
        .as_array()
        .ok_or(format!("expected a list of {len} numbers"))?;
    if items.len() != len {
        return Err(format!("expected {len} numbers, found {}", items.len()));
    }
    items.iter().map(json_number).collect()
}

fn json_matrix(v: &serde_json::Value, rows: usize, cols: usize) -> Result<Matrix, String> {
    let items = v
        .as_array()
        .ok_or(format!("expected {rows} rows of {cols} numbers"))?;
    if items.len() != rows {
        return Err(format!(
            "expected {rows} rows of {cols} numbers, found {} rows",
            items.len()
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(r, row)| json_vector(row, cols).map_err(|e| format!("row {r}: {e}")))
        .collect()
}

fn json_stack(
    v: &serde_json::Value,
    count: usize,
    rows: usize,
    cols: usize,
) -> Result<Vec<Matrix>, String> {
    let items = v
        .as_array()
        .ok_or(format!("expected {count} matrices of {rows} x {cols}"))?;
    if items.len() != count {
        return Err(format!(
            "expected {count} matrices of {rows} x {cols}, found {}",
            items.len()
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(k, m)| json_matrix(m, rows, cols).map_err(|e| format!("matrix {k}: {e}")))
        .collect()
}

/// Parses a params file: a JSON list of objects with the fields of the
/// generated `Params` (`phi`, `gamma`, `c` when affine, `x0`, `x_ref`,
/// `u_ref`, `a` and `b` when NC > 0), nested as in the contract. Errors name
/// the entry and the field.
pub fn parse_params(p: &Problem, text: &str) -> Result<Vec<Instance>, String> {
    let doc: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let entries = doc
        .as_array()
        .ok_or("expected a JSON list of parameter sets")?;
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let mut out = Vec::with_capacity(entries.len());
    for (k, e) in entries.iter().enumerate() {
        let obj = e
            .as_object()
            .ok_or(format!("entry {k}: expected an object"))?;
        let mut allowed = vec!["phi", "gamma", "x0", "x_ref", "u_ref"];
        if p.affine {
            allowed.push("c");
        }
        if nc > 0 {
            allowed.extend(["a", "b"]);
        }
        if let Some(extra) = obj.keys().find(|key| !allowed.contains(&key.as_str())) {
            return Err(format!(
                "entry {k}: unknown field `{extra}` (expected {})",
                allowed.join(", ")
            ));
        }
        let field = |name: &str| {
            obj.get(name)
                .ok_or(format!("entry {k}: field `{name}` is missing"))
        };
        let at = |name: &str, r: Result<Matrix, String>| {
            r.map_err(|m| format!("entry {k}: field `{name}`: {m}"))
        };
        let stack = |name: &str, r: Result<Vec<Matrix>, String>| {
            r.map_err(|m| format!("entry {k}: field `{name}`: {m}"))
        };
        let mut inst = Instance::default();
        if p.time_varying {
            inst.phi = stack("phi", json_stack(field("phi")?, n, nx, nx))?;
            inst.gamma = stack("gamma", json_stack(field("gamma")?, n, nx, nu))?;
        } else {
            inst.phi = vec![at("phi", json_matrix(field("phi")?, nx, nx))?];
            inst.gamma = vec![at("gamma", json_matrix(field("gamma")?, nx, nu))?];
        }
        if p.affine {
            inst.c = at("c", json_matrix(field("c")?, n, nx))?;
        }
        inst.x0 =
            json_vector(field("x0")?, nx).map_err(|m| format!("entry {k}: field `x0`: {m}"))?;
        inst.x_ref = at("x_ref", json_matrix(field("x_ref")?, n, nx))?;
        inst.u_ref = at("u_ref", json_matrix(field("u_ref")?, n, nu))?;
        if nc > 0 {
            inst.a = if p.per_stage_constraints {
                stack("a", json_stack(field("a")?, n, nc, nx))?
            } else {
                vec![at("a", json_matrix(field("a")?, nc, nx))?]
            };
            inst.b = at("b", json_matrix(field("b")?, n, nc))?;
        } else {
            inst.b = vec![Vec::new(); n];
        }
        out.push(inst);
    }
    Ok(out)
}

/// Whether any parameter of `inst` is NaN or infinite.
pub fn has_non_finite(inst: &Instance) -> bool {
    let mats = inst
        .phi
        .iter()
        .chain(&inst.gamma)
        .chain(&inst.a)
        .flatten()
        .flatten();
    let vecs = inst
        .c
        .iter()
        .chain(&inst.x_ref)
        .chain(&inst.u_ref)
        .chain(&inst.b)
        .flatten()
        .chain(&inst.x0);
    mats.chain(vecs).any(|v| !v.is_finite())
}

/// The body of `pvi-codegen verify`, run inside the harness crate that holds
/// the generated solver: arguments `SPEC COUNT SEED [PARAMS]`; progress on
/// stderr, the report on stdout. Ok(true) when every instance agreed.
pub fn harness_main(solver: &mut dyn GeneratedSolver, args: &[String]) -> Result<bool, String> {
    let [spec, count, seed, rest @ ..] = args else {
        return Err("harness: expected SPEC COUNT SEED [PARAMS]".into());
    };
    let p = crate::load(spec).map_err(|e| e.to_string())?;
    let count: usize = count
        .parse()
        .map_err(|_| "harness: COUNT must be a number")?;
    let seed: u64 = seed.parse().map_err(|_| "harness: SEED must be a number")?;
    let instances: Vec<(Activity, Instance)> = match rest.first() {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
            parse_params(&p, &text)
                .map_err(|e| format!("{path}: {e}"))?
                .into_iter()
                .map(|i| {
                    (
                        if has_non_finite(&i) {
                            Activity::NonFinite
                        } else {
                            Activity::Some
                        },
                        i,
                    )
                })
                .collect()
        }
        None => (0..count)
            .map(|i| {
                let a = activity_for(&p, i);
                (a, random_instance(&p, seed.wrapping_add(i as u64), a))
            })
            .collect(),
    };
    let total = instances.len();
    let step = (total / 10).max(1);
    let report = run_instances(
        &p,
        solver,
        instances.into_iter(),
        &Bars::default(),
        &mut |done, r| {
            if done % step == 0 || done == total {
                eprintln!(
                    "  {done} / {total} instances, {} disagreeing",
                    r.instances - r.agreed
                );
            }
        },
    );
    print!("{report}");
    Ok(report.all_agree())
}

/// How long the timing run solves before it measures: the first solves of
/// a process run slower (caches, branch predictors, the core's clock), and
/// the horizon timed first would pay for it.
const TIMING_WARM_UP_SECONDS: f64 = 2.0;

/// The body of `pvi-codegen scaling`'s timing run: arguments `COUNT SPEC...`,
/// one spec per solver. After a warm-up, instance i of every solver is timed
/// (best of 5 solves) before instance i + 1 of any, so that the machine's
/// drift over the run reaches every horizon alike and the ratios between
/// them hold within one run. Prints a line per solver: `median_us p99_us
/// iterations_median` and the medians of the instances with no row, some
/// rows and every row cut (`none some all`).
pub fn timing_main(
    solvers: &mut [Box<dyn GeneratedSolver>],
    args: &[String],
) -> Result<(), String> {
    let [count, specs @ ..] = args else {
        return Err("timing: expected COUNT SPEC...".into());
    };
    if specs.len() != solvers.len() {
        return Err(format!(
            "timing: {} solvers but {} specs",
            solvers.len(),
            specs.len()
        ));
    }
    let count: usize = match count.parse() {
        Ok(n) if n > 0 => n,
        _ => return Err("timing: COUNT must be a positive integer".into()),
    };
    let mut instances = Vec::with_capacity(specs.len());
    for spec in specs {
        let p = crate::load(spec).map_err(|e| e.to_string())?;
        instances.push(
            (0..count)
                .map(|i| random_instance(&p, 50_000 + i as u64, feasible_activity(i)))
                .collect::<Vec<_>>(),
        );
    }
    let warm_up = std::time::Instant::now();
    'warm: loop {
        for i in 0..count {
            for (solver, family) in solvers.iter_mut().zip(&instances) {
                solver.solve_timed(&family[i]);
            }
            if warm_up.elapsed().as_secs_f64() > TIMING_WARM_UP_SECONDS {
                break 'warm;
            }
        }
    }
    let mut times = vec![Vec::with_capacity(count); solvers.len()];
    let mut iterations = vec![Vec::with_capacity(count); solvers.len()];
    for i in 0..count {
        for (s, (solver, family)) in solvers.iter_mut().zip(&instances).enumerate() {
            let mut best = f64::INFINITY;
            let mut it = 0;
            for _ in 0..5 {
                let (o, us) = solver.solve_timed(&family[i]);
                best = best.min(us);
                it = o.iterations;
            }
            times[s].push(best);
            iterations[s].push(f64::from(it));
        }
    }
    for (t, it) in times.iter().zip(&iterations) {
        // `feasible_activity` cycles none, some, all
        let class = |c: usize| -> Vec<f64> { t.iter().skip(c).step_by(3).copied().collect() };
        let [none, some, all] = [0, 1, 2].map(|c| median(&class(c)));
        let mut sorted = t.clone();
        sorted.sort_by(f64::total_cmp);
        let p99 = sorted[((sorted.len() - 1) as f64 * 0.99) as usize];
        println!(
            "{:.2} {:.2} {} {none:.2} {some:.2} {all:.2}",
            median(t),
            p99,
            median(it)
        );
    }
    Ok(())
}
