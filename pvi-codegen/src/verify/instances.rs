//! The instance generator: random parameter sets of a family, with the
//! activity each instance aims at, and hostile (infeasible, non-finite) ones.

use super::linalg::*;
use super::reference::reference_solve;
use super::Instance;
use crate::problem::{Matrix, Problem};
use pvi_stats::Rng;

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

/// The activity instance `index` of `p`'s family gets: [`feasible_activity`]'s cycle, with infeasible and non-finite instances mixed in where the family allows them.
pub fn activity_for(p: &Problem, index: usize) -> Activity {
    let infeasible_possible =
        (p.input_bounds.is_some() || p.input_rate.is_some()) && p.state_rows > 0;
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
pub(crate) fn random_dynamics(p: &Problem, rng: &mut Rng) -> (Matrix, Matrix) {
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

/// How a draw places its rows and inputs (the defaults: [`random_instance`]'s).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Knobs {
    /// Scales the margin by which a row cuts (or clears) the optimum
    /// without rows: smaller cuts keep more instances feasible.
    pub(crate) cut_margin: f64,
    /// Input references pushed past the bounds at about a third of the
    /// entries, so that bounds bind at the optimum.
    pub(crate) push_inputs: bool,
    /// Scales the margin by which an infeasible instance's rows cannot be
    /// met: larger margins are easier for the reference to certify.
    pub(crate) infeasibility: f64,
}

impl Default for Knobs {
    fn default() -> Self {
        Knobs {
            cut_margin: 1.0,
            push_inputs: false,
            infeasibility: 1.0,
        }
    }
}

/// A seeded random instance of `p`'s family with the given activity.
/// Feasible instances are built around the optimum without state rows
/// (solved by Clarabel), so that rows cut it where `activity` says; the
/// activity is aimed at, not checked ([`super::targeted_instance`] checks it).
pub fn random_instance(p: &Problem, seed: u64, activity: Activity) -> Instance {
    draw(p, seed, activity, Knobs::default())
}

/// [`random_instance`] around given dynamics (Phi, Gamma; jittered per
/// stage when the family is time-varying): the references, the rows and
/// their placement are drawn for these dynamics, so that the rows cut the
/// optimum where `activity` says.
pub fn instance_with_dynamics(
    p: &Problem,
    seed: u64,
    activity: Activity,
    phi: Matrix,
    gamma: Matrix,
) -> Instance {
    draw_around(p, seed, activity, Knobs::default(), Some((phi, gamma)))
}

/// [`random_instance`] with its placement set by `knobs`.
pub(crate) fn draw(p: &Problem, seed: u64, activity: Activity, knobs: Knobs) -> Instance {
    draw_around(p, seed, activity, knobs, None)
}

fn draw_around(
    p: &Problem,
    seed: u64,
    activity: Activity,
    knobs: Knobs,
    dynamics: Option<(Matrix, Matrix)>,
) -> Instance {
    let mut rng = Rng::new(seed);
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let mechanical = nx == 2 * nu;
    let (phi0, gamma0) = match dynamics {
        Some(given) => given,
        None => random_dynamics(p, &mut rng),
    };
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
    if let Some(rate) = &p.input_rate {
        rate_walk(p, rate, seed, activity, &mut inst);
    }
    if let (true, Some(bounds)) = (knobs.push_inputs, &p.input_bounds) {
        // a stream of its own, so that the rest of the draw is unchanged
        let mut push = Rng::new(seed ^ 0x5EED_B0DE_u64);
        for u in inst.u_ref.iter_mut() {
            for (i, v) in u.iter_mut().enumerate() {
                if push.uniform() < 0.35 {
                    let (lo, hi) = (bounds.lower[i], bounds.upper[i]);
                    let width = hi - lo;
                    *v = if push.uniform() < 0.5 {
                        hi + push.range(0.2, 0.6) * width
                    } else {
                        lo - push.range(0.2, 0.6) * width
                    };
                }
            }
        }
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
    inst.a = (0..p.num_constraint_matrices())
        .map(|_| draw_rows(p, &mut rng, mechanical))
        .collect();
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
            let margin = scale * rng.range(0.05, 0.5) * knobs.cut_margin;
            inst.b[j - 1][i] = if cut { value - margin } else { value + margin };
        }
    }
    match activity {
        Activity::Infeasible => make_infeasible(p, &mut inst, &mut rng, knobs.infeasibility),
        Activity::NonFinite => poison(&mut inst, &mut rng),
        _ => {}
    }
    inst
}

/// u_prev and the input references as a walk whose steps are drawn against
/// the rate bounds: within half of them for [`Activity::None`], up to twice
/// them otherwise, so that the rate rows bind at about half the changes.
/// Inside the bounds when the family has them (u_prev inside keeps the
/// instance feasible: u_j = u_prev meets every bound and rate row). A
/// stream of its own, so that the rest of the draw is unchanged.
fn rate_walk(
    p: &Problem,
    rate: &crate::problem::InputRate,
    seed: u64,
    activity: Activity,
    inst: &mut Instance,
) {
    let mut walk = Rng::new(seed ^ 0x0A7E_5EED_u64);
    let reach = if activity == Activity::None { 0.5 } else { 2.0 };
    let clamp = |i: usize, v: f64, share: f64| match &p.input_bounds {
        Some(b) => {
            let (mid, half) = (
                0.5 * (b.lower[i] + b.upper[i]),
                0.5 * (b.upper[i] - b.lower[i]),
            );
            v.clamp(mid - share * half, mid + share * half)
        }
        None => v,
    };
    inst.u_prev = (0..p.inputs)
        .map(|i| {
            clamp(
                i,
                inst.u_ref[0][i] + rate.first[i] * walk.range(-reach, reach),
                1.0,
            )
        })
        .collect();
    for j in 1..p.horizon {
        for i in 0..p.inputs {
            let step = rate.step[i] * walk.range(-reach, reach);
            inst.u_ref[j][i] = clamp(i, inst.u_ref[j - 1][i] + step, 0.8);
        }
    }
}

/// One stage's constraint rows: Panda-like barrier rows [n, n / gamma] with
/// |n| = D_s for mechanical families, Gaussian rows otherwise.
fn draw_rows(p: &Problem, rng: &mut Rng, mechanical: bool) -> Matrix {
    let (nx, nu, nc) = (p.states, p.inputs, p.state_rows);
    (0..nc)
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
        .collect()
}

/// b_1 below the smallest value a_1' x_1 takes over u_0's box (the input
/// bounds, intersected with the rate rows' box around u_prev); without
/// either, stage 1's second row the first one's opposite, beyond it.
pub(crate) fn make_infeasible(p: &Problem, inst: &mut Instance, rng: &mut Rng, margin: f64) {
    let Some((lower, upper)) = first_input_box(p, inst) else {
        contradict_rows(p, inst, rng, margin);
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
        least += (g * lower[u]).min(g * upper[u]);
    }
    let scale = row.iter().map(|v| v.abs()).sum::<f64>();
    inst.b[0][0] = least - scale * rng.range(0.01, 0.2) * margin;
}

/// The box u_0 must lie in: the input bounds and the rate rows' box around
/// u_prev, whichever the family has (None with neither).
fn first_input_box(p: &Problem, inst: &Instance) -> Option<(Vec<f64>, Vec<f64>)> {
    let bounds = p
        .input_bounds
        .as_ref()
        .map(|b| (b.lower.clone(), b.upper.clone()));
    let rate = p.input_rate.as_ref().map(|r| {
        let lower: Vec<f64> = (0..p.inputs).map(|i| inst.u_prev[i] - r.first[i]).collect();
        let upper: Vec<f64> = (0..p.inputs).map(|i| inst.u_prev[i] + r.first[i]).collect();
        (lower, upper)
    });
    match (bounds, rate) {
        (Some((bl, bu)), Some((rl, ru))) => Some((
            bl.iter().zip(&rl).map(|(a, b)| a.max(*b)).collect(),
            bu.iter().zip(&ru).map(|(a, b)| a.min(*b)).collect(),
        )),
        (one, other) => one.or(other),
    }
}

/// Replace one parameter by NaN, +inf or -inf.
pub(crate) fn poison(inst: &mut Instance, rng: &mut Rng) {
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
        3 if !inst.u_prev.is_empty() && rng.uniform() < 0.5 => inst.u_prev[0] = bad,
        3 => inst.u_ref[0][0] = bad,
        _ => {
            let j = rng.below(inst.x_ref.len());
            inst.x_ref[j][0] = bad;
        }
    }
}

/// Rows 0 and 1 of stage 1 made contradictory: a'x <= b and -a'x <= -b - m,
/// m > 0. With a shared A, row 1 is loosened at the other stages.
fn contradict_rows(p: &Problem, inst: &mut Instance, rng: &mut Rng, margin: f64) {
    if p.state_rows < 2 {
        return;
    }
    let row: Vec<f64> = inst.a[0][0].iter().map(|v| -v).collect();
    let scale = row.iter().map(|v| v.abs()).sum::<f64>().max(1e-12);
    inst.a[0][1] = row;
    inst.b[0][1] = -inst.b[0][0] - scale * rng.range(0.01, 0.2) * margin;
    if !p.per_stage_constraints {
        for b in inst.b.iter_mut().skip(1) {
            b[1] = 1e3 * scale;
        }
    }
}
