//! Dense helpers for the instance generator: products, the matrix
//! exponential and zero-order hold, random SPD matrices, inverses.

use crate::problem::Matrix;
use pvi_stats::Rng;

pub(crate) fn zeros(r: usize, c: usize) -> Matrix {
    vec![vec![0.0; c]; r]
}

pub(crate) fn matmul(a: &Matrix, b: &Matrix) -> Matrix {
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

pub(crate) fn matvec(a: &Matrix, x: &[f64]) -> Vec<f64> {
    a.iter()
        .map(|r| r.iter().zip(x).map(|(p, q)| p * q).sum())
        .collect()
}

pub(crate) fn dotv(a: &[f64], b: &[f64]) -> f64 {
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

pub(crate) fn inverse(m: &Matrix) -> Matrix {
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
