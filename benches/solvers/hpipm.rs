//! HPIPM (its OCP QP interior point: a Riccati recursion on the stages,
//! BLASFEO's kernels) on the same instances as the generated solver, in
//! each of its four modes at their default settings, with its
//! accuracy against Clarabel at 1e-12.
//!
//! The family maps onto HPIPM's stages k = 0..N with x_0 eliminated
//! (nx_0 = 0, b_0 = Phi x_0 + c_0), the weights doubled (HPIPM's cost has
//! a half), the state rows as general rows with the lower side masked,
//! soft rows as HPIPM's soft constraints (Z = 2 rho_2, z = rho_1), and
//! input-rate rows through the state augmented with the last input,
//! x~_k = (x_k, u_{k-1}): at stage 0 they bound u_0 around u_prev.

use crate::common::{accuracy, best_of_three_us, check_reference};
use pvi_codegen::verify::{self, GeneratedSolver, Instance, Matrix, Outcome, Status};
use pvi_codegen::Problem;
use pvi_hpipm::{Dims, Field, IndexField, Mode, OcpQp};
use pvi_stats::Summary;

/// Far beyond any row of the bench's families: a side HPIPM's mask drops.
const NO_BOUND: f64 = 1e20;

fn column_major(m: &Matrix, scale: f64) -> Vec<f64> {
    let cols = m.first().map_or(0, Vec::len);
    (0..cols)
        .flat_map(|c| m.iter().map(move |row| scale * row[c]))
        .collect()
}

fn times(m: &Matrix, v: &[f64], scale: f64) -> Vec<f64> {
    m.iter()
        .map(|row| scale * row.iter().zip(v).map(|(a, b)| a * b).sum::<f64>())
        .collect()
}

/// A column-major rows x cols matrix with `block` (column-major, r x c) at (r0, c0).
fn embed(rows: usize, cols: usize, parts: &[(usize, usize, usize, usize, &[f64])]) -> Vec<f64> {
    let mut out = vec![0.0; rows * cols];
    for &(r0, c0, r, c, block) in parts {
        for j in 0..c {
            for i in 0..r {
                out[(c0 + j) * rows + r0 + i] = block[j * r + i];
            }
        }
    }
    out
}

fn identity(n: usize, scale: f64) -> Vec<f64> {
    (0..n * n)
        .map(|i| if i % (n + 1) == 0 { scale } else { 0.0 })
        .collect()
}

/// The stage sizes of `p`'s family in HPIPM's form.
pub fn dims(p: &Problem) -> Dims {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let rate = p.input_rate.is_some();
    let stage = |k: usize, before: usize, inside: usize, last: usize| match k {
        0 => before,
        k if k == n => last,
        _ => inside,
    };
    let nxa = nx + if rate { nu } else { 0 };
    let bounded = p.input_bounds.is_some();
    let rate_rows = if rate { nu } else { 0 };
    Dims {
        nx: (0..=n).map(|k| stage(k, 0, nxa, nxa)).collect(),
        nu: (0..=n).map(|k| stage(k, nu, nu, 0)).collect(),
        nbu: (0..=n)
            .map(|k| {
                stage(
                    k,
                    if bounded || rate { nu } else { 0 },
                    if bounded { nu } else { 0 },
                    0,
                )
            })
            .collect(),
        ng: (0..=n).map(|k| stage(k, 0, nc + rate_rows, nc)).collect(),
        ns: (0..=n)
            .map(|k| {
                if k > 0 && p.soft_rows.is_some() {
                    nc
                } else {
                    0
                }
            })
            .collect(),
    }
}

/// Every field of one instance, computed before the timing.
pub struct StageData {
    fields: Vec<(Field, usize, Vec<f64>)>,
    indices: Vec<(IndexField, usize, Vec<i32>)>,
}

/// `inst` in HPIPM's form (see the module's documentation).
pub fn stage_data(p: &Problem, inst: &Instance) -> StageData {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let d = dims(p);
    let augment = if p.input_rate.is_some() { nu } else { 0 };
    let nxa = nx + augment;
    let (mut fields, mut indices) = (Vec::new(), Vec::new());
    for k in 0..n {
        let m = if p.time_varying { k } else { 0 };
        let gamma = column_major(&inst.gamma[m], 1.0);
        let eye = identity(nu, 1.0);
        let mut b: Vec<f64> = if p.affine {
            inst.c[k].clone()
        } else {
            vec![0.0; nx]
        };
        if k == 0 {
            for (bi, v) in b.iter_mut().zip(times(&inst.phi[m], &inst.x0, 1.0)) {
                *bi += v;
            }
        } else {
            let phi = column_major(&inst.phi[m], 1.0);
            fields.push((Field::A, k, embed(nxa, nxa, &[(0, 0, nx, nx, &phi)])));
        }
        fields.push((
            Field::B,
            k,
            embed(
                nxa,
                nu,
                &[(0, 0, nx, nu, &gamma), (nx, 0, augment, nu, &eye)],
            ),
        ));
        b.resize(nxa, 0.0);
        fields.push((Field::LittleB, k, b));
        fields.push((Field::R, k, column_major(&p.input_weight, 2.0)));
        fields.push((
            Field::LittleR,
            k,
            times(&p.input_weight, &inst.u_ref[k], -2.0),
        ));
        if d.nbu[k] > 0 {
            let (mut lo, mut hi) = match &p.input_bounds {
                Some(bounds) => (bounds.lower.clone(), bounds.upper.clone()),
                None => (vec![-NO_BOUND; nu], vec![NO_BOUND; nu]),
            };
            if let (0, Some(rate)) = (k, &p.input_rate) {
                for i in 0..nu {
                    lo[i] = lo[i].max(inst.u_prev[i] - rate.first[i]);
                    hi[i] = hi[i].min(inst.u_prev[i] + rate.first[i]);
                }
            }
            indices.push((IndexField::Idxbu, k, (0..nu as i32).collect()));
            fields.push((Field::Lbu, k, lo));
            fields.push((Field::Ubu, k, hi));
        }
    }
    for k in 1..=n {
        let w = p.weight_of_state(k);
        let q = embed(nxa, nxa, &[(0, 0, nx, nx, &column_major(w, 2.0))]);
        let mut lin = times(w, &inst.x_ref[k - 1], -2.0);
        lin.resize(nxa, 0.0);
        fields.push((Field::Q, k, q));
        fields.push((Field::LittleQ, k, lin));
        let ng = d.ng[k];
        if ng == 0 {
            continue;
        }
        let no_rows = Matrix::new();
        let rows = match nc {
            0 => &no_rows,
            _ => &inst.a[if p.per_stage_constraints { k - 1 } else { 0 }],
        };
        let rate_rows = ng - nc;
        let minus_eye = identity(rate_rows, -1.0);
        let c = embed(
            ng,
            nxa,
            &[
                (0, 0, nc, nx, &column_major(rows, 1.0)),
                (nc, nx, rate_rows, rate_rows, &minus_eye),
            ],
        );
        fields.push((Field::C, k, c));
        let (mut lg, mut ug, mut mask) =
            (vec![-NO_BOUND; nc], inst.b[k - 1].clone(), vec![0.0; nc]);
        if let Some(rate) = &p.input_rate {
            if k < n {
                let eye = identity(nu, 1.0);
                fields.push((Field::D, k, embed(ng, nu, &[(nc, 0, nu, nu, &eye)])));
                lg.extend(rate.step.iter().map(|s| -s));
                ug.extend(&rate.step);
                mask.extend(vec![1.0; nu]);
            }
        }
        fields.push((Field::Lg, k, lg));
        fields.push((Field::Ug, k, ug));
        fields.push((Field::LgMask, k, mask));
        if let Some(soft) = &p.soft_rows {
            let first_row = (d.nbu[k]) as i32;
            indices.push((
                IndexField::Idxs,
                k,
                (0..nc as i32).map(|i| first_row + i).collect(),
            ));
            for (field, v) in [
                (Field::Zl, 2.0 * soft.quadratic),
                (Field::Zu, 2.0 * soft.quadratic),
                (Field::LittleZl, soft.linear),
                (Field::LittleZu, soft.linear),
            ] {
                fields.push((field, k, vec![v; nc]));
            }
        }
    }
    StageData { fields, indices }
}

fn load(qp: &mut OcpQp, data: &StageData) {
    for (field, k, v) in &data.indices {
        qp.set_index(*field, *k, v);
    }
    for (field, k, v) in &data.fields {
        qp.set(*field, *k, v);
    }
}

/// HPIPM's solution in the contract's layout, its cost evaluated at it as
/// ours is (`verify::cost_at`: the soft rows' slacks at their least).
fn outcome(p: &Problem, inst: &Instance, qp: &mut OcpQp, iterations: usize) -> Outcome {
    let n = p.horizon;
    let mut o = Outcome {
        status: Some(Status::Solved),
        u: (0..n).map(|k| qp.u(k)).collect(),
        x: (1..=n).map(|k| qp.x(k)[..p.states].to_vec()).collect(),
        iterations: iterations as u32,
        ..Outcome::default()
    };
    o.objective = verify::cost_at(p, inst, &o).expect("the contract's layout");
    o
}

pub fn header() {
    println!("\nHPIPM from {}", pvi_hpipm::LIBRARY_FOLDER);
    println!("\n| family | HPIPM mode | generated median / p99 [us] | its error objective / solution | HPIPM solve median / p99 [us] | set + solve median / p99 [us] | its error (over Success) | iterations median / max | HPIPM set + solve / generated | not Success |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
}

/// One row per HPIPM mode for `insts` of `p`'s family.
pub fn hpipm_family(
    p: &Problem,
    label: &str,
    solver: &mut dyn GeneratedSolver,
    insts: &[Instance],
) {
    let checked: Vec<(&Instance, Outcome, StageData)> = insts
        .iter()
        .filter_map(|inst| Some((inst, check_reference(p, inst)?, stage_data(p, inst))))
        .collect();
    let (mut ours, mut ours_accuracy) = (Vec::new(), accuracy::Worst::default());
    for (inst, check, _) in &checked {
        let (outcome, us) = (0..3)
            .map(|_| solver.solve_timed(inst))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("three solves");
        ours_accuracy.add(&outcome, check);
        ours.push(us);
    }
    let o = Summary::of(&ours);
    for mode in [Mode::SpeedAbs, Mode::Speed, Mode::Balance, Mode::Robust] {
        let mut qp = OcpQp::new(&dims(p), mode);
        let (mut solve, mut set_solve, mut iterations) = (Vec::new(), Vec::new(), Vec::new());
        let (mut worst, mut failed) = (accuracy::Worst::default(), 0);
        for (inst, check, data) in &checked {
            set_solve.push(best_of_three_us(|| {
                load(&mut qp, data);
                qp.solve();
            }));
            let (mut status, mut it) = (pvi_hpipm::Status::Success, 0);
            solve.push(best_of_three_us(|| (status, it) = qp.solve()));
            iterations.push(it as f64);
            if status == pvi_hpipm::Status::Success {
                worst.add(&outcome(p, inst, &mut qp, it), check);
            } else {
                failed += 1;
            }
        }
        let [s, ss, it] = [&solve, &set_solve, &iterations].map(|v| Summary::of(v));
        println!(
            "| {label} | {} | {:.1} / {:.1} | {ours_accuracy} | {:.1} / {:.1} | {:.1} / {:.1} | {worst} | {:.0} / {:.0} | {:.1}x | {failed} / {} |",
            mode.name(),
            o.median,
            o.p99,
            s.median,
            s.p99,
            ss.median,
            ss.p99,
            it.median,
            it.max,
            ss.median / o.median,
            checked.len(),
        );
    }
}
