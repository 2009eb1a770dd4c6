//! Degenerate optima: where the active constraints' gradients are linearly
//! dependent (LICQ fails), the multipliers are not unique, and two correct
//! solvers may report different ones. An input that leaves its bound at the
//! full rate and comes back (u_j = u_lo, u_{j+1} - u_j = delta,
//! u_{j+2} - u_{j+1} = -delta, u_{j+2} = u_lo) is such a point: four active
//! rows on three variables.
//!
//! There the comparison asks what any two valid sets share: at the same z,
//! stationarity P z + q + E'nu + G'lam = 0 holds for both, so
//! G'(lam - lam_ref) lies in the range of E' (Nocedal and Wright, section 12.3).

use super::reference::QpData;
use super::Outcome;
use crate::problem::Problem;

/// A row is active when its slack is at most this fraction of 1 + |b|.
const ACTIVE: f64 = 1e-7;

/// Dense rows of the constraint matrix [E; G] (Clarabel's A).
pub(super) fn dense_rows(data: &QpData) -> Vec<Vec<f64>> {
    let a = &data.a;
    let mut rows = vec![vec![0.0; a.n]; a.m];
    for col in 0..a.n {
        for k in a.colptr[col]..a.colptr[col + 1] {
            rows[a.rowval[k]][col] = a.nzval[k];
        }
    }
    rows
}

/// The primal vector z of an outcome in Clarabel's column order (u_0, x_1,
/// ..., u_{N-1}, x_N, then the slacks). A soft row's slack, which the
/// outcome does not carry, is the row's violation max(0, a'x - b): the
/// minimiser of rho_1 sigma + rho_2 sigma^2 over sigma >= max(0, a'x - b).
/// None when the outcome has the wrong size.
pub(super) fn primal(p: &Problem, data: &QpData, o: &Outcome) -> Option<Vec<f64>> {
    if o.u.len() != p.horizon || o.x.len() != p.horizon {
        return None;
    }
    let mut z = Vec::with_capacity(p.num_primal());
    for (u, x) in o.u.iter().zip(&o.x) {
        z.extend_from_slice(u);
        z.extend_from_slice(x);
    }
    z.resize(p.num_primal(), 0.0);
    if p.soft_rows.is_some() {
        let rows = dense_rows(data);
        for j in 1..=p.horizon {
            for i in 0..p.state_rows {
                let row = data.equalities + (j - 1) * p.state_rows + i;
                // the slack's own entry is still 0 here: this is a'x
                let ax: f64 = rows[row].iter().zip(&z).map(|(a, z)| a * z).sum();
                z[p.slack_index(j, i)] = (ax - data.b[row]).max(0.0);
            }
        }
    }
    Some(z)
}

/// Rank of `rows` by Gaussian elimination with partial pivoting; entries
/// below `tol` times the largest count as zero.
fn rank(mut rows: Vec<Vec<f64>>, tol: f64) -> usize {
    let cols = rows.first().map_or(0, Vec::len);
    let scale = rows
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let mut r = 0;
    for c in 0..cols {
        if r == rows.len() {
            break;
        }
        let (best, size) = (r..rows.len())
            .map(|i| (i, rows[i][c].abs()))
            .fold((r, 0.0), |b, x| if x.1 > b.1 { x } else { b });
        if size <= tol * scale {
            continue;
        }
        rows.swap(r, best);
        let pivot = rows[r].clone();
        for row in rows.iter_mut().skip(r + 1) {
            let f = row[c] / pivot[c];
            if f != 0.0 {
                for (v, p) in row.iter_mut().zip(&pivot).skip(c) {
                    *v -= f * p;
                }
            }
        }
        r += 1;
    }
    r
}

/// The inequality multipliers of an outcome in Clarabel's row order:
/// state rows, upper then lower bounds, the slacks' sigma >= 0, upper then
/// lower rate rows. A slack's multiplier, which the outcome does not carry,
/// follows from stationarity in sigma: rho_1 + 2 rho_2 sigma - y.
pub(super) fn inequality_multipliers(p: &Problem, o: &Outcome, z: &[f64]) -> Vec<f64> {
    let flat = |v: &[Vec<f64>]| v.iter().flatten().copied().collect::<Vec<_>>();
    let mut out = flat(&o.y);
    out.extend(flat(&o.y_upper));
    out.extend(flat(&o.y_lower));
    if let Some(soft) = &p.soft_rows {
        for j in 1..=p.horizon {
            for i in 0..p.state_rows {
                let sigma = z[p.slack_index(j, i)];
                let y =
                    o.y.get(j - 1)
                        .and_then(|y| y.get(i))
                        .copied()
                        .unwrap_or(0.0);
                out.push(soft.linear + 2.0 * soft.quadratic * sigma - y);
            }
        }
    }
    out.extend(flat(&o.y_rate_upper));
    out.extend(flat(&o.y_rate_lower));
    out
}

/// Whether the reference's optimum is degenerate: its active rows and the
/// dynamics are linearly dependent.
pub(crate) fn is_degenerate(p: &Problem, data: &QpData, reference: &Outcome) -> bool {
    let Some(z) = primal(p, data, reference) else {
        return false;
    };
    let rows = dense_rows(data);
    let active: Vec<Vec<f64>> = rows
        .iter()
        .enumerate()
        .filter(|(i, row)| {
            *i < data.equalities || {
                let az: f64 = row.iter().zip(&z).map(|(a, z)| a * z).sum();
                data.b[*i] - az <= ACTIVE * (1.0 + data.b[*i].abs())
            }
        })
        .map(|(_, row)| row.clone())
        .collect();
    let count = active.len();
    count > z.len() || rank(active, 1e-10) < count
}

/// ||G'(lam - lam_ref) - E'nu||_inf for the best nu (least squares): zero
/// when both outcomes' multipliers satisfy stationarity at the same z.
/// None when the layouts differ.
pub(crate) fn stationarity_gap(
    p: &Problem,
    data: &QpData,
    ours: &Outcome,
    reference: &Outcome,
) -> Option<f64> {
    let (Some(z), Some(z_ref)) = (primal(p, data, ours), primal(p, data, reference)) else {
        return None;
    };
    let (a, b) = (
        inequality_multipliers(p, ours, &z),
        inequality_multipliers(p, reference, &z_ref),
    );
    let rows = dense_rows(data);
    let ne = data.equalities;
    if a.len() != b.len() || a.len() != rows.len() - ne {
        return None;
    }
    // v = G'(lam - lam_ref)
    let mut v = vec![0.0; data.a.n];
    for (k, row) in rows[ne..].iter().enumerate() {
        let d = a[k] - b[k];
        if d != 0.0 {
            for (vi, g) in v.iter_mut().zip(row) {
                *vi += d * g;
            }
        }
    }
    Some(outside_range(&rows[..ne], &v))
}

/// ||v - E'nu||_inf for the nu of least squares, E E' nu = E v (E, the
/// dynamics, has full row rank: the identity on each x_{j+1}).
pub(super) fn outside_range(e: &[Vec<f64>], v: &[f64]) -> f64 {
    let ne = e.len();
    let mut m: Vec<Vec<f64>> = (0..ne)
        .map(|i| {
            (0..ne)
                .map(|k| e[i].iter().zip(&e[k]).map(|(x, y)| x * y).sum())
                .collect()
        })
        .collect();
    let mut rhs: Vec<f64> = e
        .iter()
        .map(|r| r.iter().zip(v).map(|(x, y)| x * y).sum())
        .collect();
    // Cholesky in place, then the two triangular solves
    for c in 0..ne {
        let mut d = m[c][c];
        for k in 0..c {
            d -= m[c][k] * m[c][k];
        }
        let d = d.max(f64::MIN_POSITIVE).sqrt();
        m[c][c] = d;
        for r in c + 1..ne {
            let mut s = m[r][c];
            for k in 0..c {
                s -= m[r][k] * m[c][k];
            }
            m[r][c] = s / d;
        }
    }
    for i in 0..ne {
        let s: f64 = (0..i).map(|k| m[i][k] * rhs[k]).sum();
        rhs[i] = (rhs[i] - s) / m[i][i];
    }
    for i in (0..ne).rev() {
        let s: f64 = (i + 1..ne).map(|k| m[k][i] * rhs[k]).sum();
        rhs[i] = (rhs[i] - s) / m[i][i];
    }
    let mut gap = 0.0f64;
    for (c, vc) in v.iter().enumerate() {
        let en: f64 = (0..ne).map(|i| e[i][c] * rhs[i]).sum();
        gap = gap.max((vc - en).abs());
    }
    gap
}

#[cfg(test)]
mod tests {
    use super::rank;

    #[test]
    fn rank_counts_independent_rows() {
        let rows = vec![
            vec![1.0, 0.0, 0.0],
            vec![-1.0, 1.0, 0.0],
            vec![0.0, -1.0, 1.0],
            vec![0.0, 0.0, 1.0],
        ];
        assert_eq!(rank(rows.clone(), 1e-12), 3);
        assert_eq!(rank(rows[..3].to_vec(), 1e-12), 3);
        assert_eq!(rank(vec![vec![1.0, 2.0], vec![2.0, 4.0]], 1e-12), 1);
    }
}
