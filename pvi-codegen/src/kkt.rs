//! The KKT structure of one QP family.
//!
//! With the QP written as
//!
//! ```text
//! minimise ½ z'Pz + q'z   subject to   E z = d,   G z + s = h,   s >= 0
//! ```
//!
//! each interior-point iteration solves the Newton system (slacks eliminated)
//!
//! ```text
//! [ P   E'  G' ] [dz ]   [ r_z ]
//! [ E   0   0  ] [dnu] = [ r_nu]
//! [ G   0  -W  ] [dlam]  [ r_lam]      W = diag(s / lam)
//! ```
//!
//! With soft rows (`[constraints] soft_penalty`), z ends with the slacks
//! sigma and G has a -1 on each slack in its row and in its own row
//! -sigma <= 0. Input-rate rows (`[constraints] input_rate`) come last:
//! u_j - u_{j-1} <= delta, then -(u_j - u_{j-1}) <= delta, with u_{-1} the
//! parameter `u_prev` moved into h at j = 0.
//!
//! The matrix without `-W` is `K_struct`: it holds the weights (constants of
//! the spec) and the dynamics and constraint matrices (parameters), and does
//! not change between iterations. Nodes are numbered z, then nu, then lam.

use crate::problem::Problem;
use std::collections::BTreeMap;

/// What a KKT row/column stands for; its pivot sign follows from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    /// A primal variable: positive pivot.
    Primal,
    /// A dynamics multiplier: negative pivot.
    Equality,
    /// An inequality multiplier: negative pivot, diagonal -W_i.
    Inequality,
}

/// A runtime parameter entry of `K_struct`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum ParamSource {
    /// Phi_k(row, col); k is the dynamics index (0 when shared).
    Phi { k: usize, row: usize, col: usize },
    /// Gamma_k(row, col).
    Gamma { k: usize, row: usize, col: usize },
    /// The row-scaled A_k(row, col) of the state constraints.
    ConstraintRow { k: usize, row: usize, col: usize },
}

/// The value of one entry of `K_struct`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Coef {
    /// Known at generation time (weights, the identity of x_{j+1}, bound rows).
    Const(f64),
    /// A parameter, possibly negated.
    Param { source: ParamSource, negate: bool },
}

/// The sparsity pattern and symbolic entries of the KKT matrix.
#[derive(Clone, Debug)]
pub struct Kkt {
    /// Number of nodes: NZ + NE + NI.
    pub size: usize,
    pub num_primal: usize,
    pub num_equalities: usize,
    pub num_inequalities: usize,
    pub kinds: Vec<NodeKind>,
    /// Human-readable names (`u_0[1]`, `x_3[2]`, `nu_2[0]`, `lam_1[0]`, ...).
    pub labels: Vec<String>,
    /// Stage of each node (for the stage-wise ordering): u_j and nu_j at j, x_j at j.
    pub stage: Vec<usize>,
    /// Diagonal of `K_struct` (`Const(0)` for multipliers).
    pub diag: Vec<Coef>,
    /// Strictly lower entries `(row, col)`, row > col, of `K_struct`.
    pub lower: BTreeMap<(usize, usize), Coef>,
}

impl Kkt {
    /// Builds the KKT structure of `p`.
    pub fn build(p: &Problem) -> Kkt {
        let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
        let nz = p.num_primal();
        let ne = p.num_equalities();
        let ni = p.num_inequalities();
        let size = nz + ne + ni;
        let mut kkt = Kkt {
            size,
            num_primal: nz,
            num_equalities: ne,
            num_inequalities: ni,
            kinds: Vec::with_capacity(size),
            labels: Vec::with_capacity(size),
            stage: Vec::with_capacity(size),
            diag: vec![Coef::Const(0.0); size],
            lower: BTreeMap::new(),
        };
        // z = (u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N)
        for j in 0..n {
            for i in 0..nu {
                kkt.push(NodeKind::Primal, format!("u_{j}[{i}]"), j);
            }
            for i in 0..nx {
                kkt.push(NodeKind::Primal, format!("x_{}[{i}]", j + 1), j + 1);
            }
        }
        // soft rows: sigma_1, ..., sigma_N after x_N
        for j in 1..=p.num_slacks() / nc.max(1) {
            for i in 0..nc {
                kkt.push(NodeKind::Primal, format!("sigma_{j}[{i}]"), j);
            }
        }
        for j in 0..n {
            for i in 0..nx {
                kkt.push(NodeKind::Equality, format!("nu_{j}[{i}]"), j);
            }
        }
        for j in 1..=n {
            for i in 0..nc {
                kkt.push(NodeKind::Inequality, format!("lam_{j}[{i}]"), j);
            }
        }
        if p.input_bounds.is_some() {
            for (side, _) in [("hi", 1.0), ("lo", -1.0)] {
                for j in 0..n {
                    for i in 0..nu {
                        kkt.push(NodeKind::Inequality, format!("lam_{side}_{j}[{i}]"), j);
                    }
                }
            }
        }
        for j in 1..=p.num_slacks() / nc.max(1) {
            for i in 0..nc {
                kkt.push(NodeKind::Inequality, format!("lam_sigma_{j}[{i}]"), j);
            }
        }
        if p.input_rate.is_some() {
            for side in ["hi", "lo"] {
                for j in 0..n {
                    for i in 0..nu {
                        kkt.push(NodeKind::Inequality, format!("lam_rate_{side}_{j}[{i}]"), j);
                    }
                }
            }
        }

        // P: 2R on each u_j, 2Q (2Q_N at j = N) on each x_j.
        for j in 0..n {
            kkt.block_weight(p.u_index(j), &p.input_weight);
            kkt.block_weight(p.x_index(j + 1), p.weight_of_state(j + 1));
        }
        // 2 rho_2 on each slack.
        if let Some(soft) = &p.soft_rows {
            for j in 1..=n {
                for i in 0..nc {
                    let at = p.slack_index(j, i);
                    kkt.set(at, at, Coef::Const(2.0 * soft.quadratic));
                }
            }
        }
        // E: row block j is x_{j+1} - Phi_j x_j - Gamma_j u_j = c_j (+ Phi x_0 at j = 0).
        for j in 0..n {
            let k = if p.time_varying { j } else { 0 };
            let row0 = nz + j * nx;
            for r in 0..nx {
                kkt.set(row0 + r, p.x_index(j + 1) + r, Coef::Const(1.0));
                for c in 0..nu {
                    let source = ParamSource::Gamma { k, row: r, col: c };
                    kkt.set(
                        row0 + r,
                        p.u_index(j) + c,
                        Coef::Param {
                            source,
                            negate: true,
                        },
                    );
                }
                if j > 0 {
                    for c in 0..nx {
                        let source = ParamSource::Phi { k, row: r, col: c };
                        kkt.set(
                            row0 + r,
                            p.x_index(j) + c,
                            Coef::Param {
                                source,
                                negate: true,
                            },
                        );
                    }
                }
            }
        }
        // G: the (row-scaled) state rows A_j x_j <= b_j, then u_j <= u_hi and -u_j <= -u_lo.
        let lam0 = nz + ne;
        for j in 1..=n {
            let k = if p.per_stage_constraints { j - 1 } else { 0 };
            for i in 0..nc {
                for c in 0..nx {
                    let source = ParamSource::ConstraintRow { k, row: i, col: c };
                    kkt.set(
                        lam0 + (j - 1) * nc + i,
                        p.x_index(j) + c,
                        Coef::Param {
                            source,
                            negate: false,
                        },
                    );
                }
            }
        }
        // Soft rows: A_j x_j - sigma_j <= b_j, and -sigma_j <= 0 after the bounds.
        if p.soft_rows.is_some() {
            let sigma0 = lam0 + p.slack_rows().start;
            for j in 1..=n {
                for i in 0..nc {
                    let (row, slack) = ((j - 1) * nc + i, p.slack_index(j, i));
                    kkt.set(lam0 + row, slack, Coef::Const(-1.0));
                    kkt.set(sigma0 + row, slack, Coef::Const(-1.0));
                }
            }
        }
        kkt.input_rows(p, lam0);
        kkt
    }

    /// G's rows on the inputs alone: u_j <= u_hi and -u_j <= -u_lo after
    /// the state rows, the rate rows u_j - u_{j-1} <= delta and
    /// -(u_j - u_{j-1}) <= delta after every other row.
    fn input_rows(&mut self, p: &Problem, lam0: usize) {
        let (n, nu, nc) = (p.horizon, p.inputs, p.state_rows);
        let kkt = self;
        if p.input_bounds.is_some() {
            let hi0 = lam0 + n * nc;
            let lo0 = hi0 + n * nu;
            for j in 0..n {
                for i in 0..nu {
                    kkt.set(hi0 + j * nu + i, p.u_index(j) + i, Coef::Const(1.0));
                    kkt.set(lo0 + j * nu + i, p.u_index(j) + i, Coef::Const(-1.0));
                }
            }
        }
        if p.input_rate.is_some() {
            let hi0 = lam0 + p.rate_row_offset();
            let lo0 = hi0 + n * nu;
            for j in 0..n {
                for i in 0..nu {
                    kkt.set(hi0 + j * nu + i, p.u_index(j) + i, Coef::Const(1.0));
                    kkt.set(lo0 + j * nu + i, p.u_index(j) + i, Coef::Const(-1.0));
                    if j > 0 {
                        kkt.set(hi0 + j * nu + i, p.u_index(j - 1) + i, Coef::Const(-1.0));
                        kkt.set(lo0 + j * nu + i, p.u_index(j - 1) + i, Coef::Const(1.0));
                    }
                }
            }
        }
    }

    fn push(&mut self, kind: NodeKind, label: String, stage: usize) {
        self.kinds.push(kind);
        self.labels.push(label);
        self.stage.push(stage);
    }

    /// 2W on the diagonal block starting at `at`; structural zeros are left out.
    fn block_weight(&mut self, at: usize, w: &[Vec<f64>]) {
        for (r, row) in w.iter().enumerate() {
            for (c, &v) in row.iter().enumerate().take(r + 1) {
                if v != 0.0 {
                    self.set(at + r, at + c, Coef::Const(2.0 * v));
                }
            }
        }
    }

    fn set(&mut self, row: usize, col: usize, coef: Coef) {
        if row == col {
            self.diag[row] = coef;
        } else {
            let key = if row > col { (row, col) } else { (col, row) };
            self.lower.insert(key, coef);
        }
    }

    /// Structural neighbours of every node (both triangles).
    pub fn adjacency(&self) -> Vec<Vec<usize>> {
        let mut adj = vec![Vec::new(); self.size];
        for &(r, c) in self.lower.keys() {
            adj[r].push(c);
            adj[c].push(r);
        }
        adj
    }

    /// Nonzeros of the lower triangle, diagonal included.
    pub fn nonzeros(&self) -> usize {
        self.lower.len() + self.size
    }
}
