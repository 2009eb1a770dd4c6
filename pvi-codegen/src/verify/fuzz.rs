//! Hostile parameter sets through a generated solver (`pvi-codegen fuzz`):
//! each case is a seeded instance of the family (`random_instance`) spoiled
//! in one of [`KINDS`]'s ways, solved under `catch_unwind`. The solver must
//! never panic, never return a non-finite number in a Solved solution, say
//! InvalidInput exactly when a parameter is not finite, and stay within its
//! iteration bound.

use super::instances::{random_instance, Activity};
use super::params_json::has_non_finite;
use super::{GeneratedSolver, Instance, Outcome, Status};
use crate::problem::Problem;
use pvi_stats::Rng;
use std::collections::BTreeMap;
use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The ways a case is spoiled, in the order of the report.
pub const KINDS: [&str; 11] = [
    "valid",
    "non_finite",
    "huge",
    "tiny",
    "singular_phi",
    "unstable_phi",
    "random_phi",
    "zero_gamma",
    "unreachable_b",
    "zero_rows",
    "stage_extremes",
];

/// Every parameter entry of an instance, mutably, in a fixed order.
fn entries(inst: &mut Instance) -> Vec<&mut f64> {
    let Instance {
        phi,
        gamma,
        c,
        x0,
        x_ref,
        u_ref,
        a,
        b,
        u_prev,
    } = inst;
    let mats = phi.iter_mut().chain(gamma.iter_mut()).chain(a.iter_mut());
    let vecs = c
        .iter_mut()
        .chain(x_ref.iter_mut())
        .chain(u_ref.iter_mut())
        .chain(b.iter_mut());
    mats.flatten()
        .flatten()
        .chain(vecs.flatten())
        .chain(x0.iter_mut())
        .chain(u_prev.iter_mut())
        .collect()
}

/// A value no solver should choke on, or NaN and the infinities.
fn extreme(rng: &mut Rng, finite_only: bool) -> f64 {
    let sign = if rng.chance(0.5) { 1.0 } else { -1.0 };
    match rng.below(if finite_only { 4 } else { 7 }) {
        0 => sign * 1e300 * rng.range(0.1, 1.0),
        1 => sign * 1e-300 * rng.range(0.1, 1.0),
        2 => sign * 1e150,
        3 => 0.0,
        4 => f64::NAN,
        5 => f64::INFINITY,
        _ => f64::NEG_INFINITY,
    }
}

/// Seeded instances of the family the cases spoil: drawing one (a matrix
/// exponential, a reference solve of the dynamics) costs more than solving it.
pub const BASE_INSTANCES: u64 = 256;

/// The [`BASE_INSTANCES`] of seed `seed`.
pub fn base_instances(p: &Problem, seed: u64) -> Vec<Instance> {
    (0..BASE_INSTANCES)
        .map(|i| {
            random_instance(
                p,
                seed.wrapping_mul(1_000_003).wrapping_add(i),
                Activity::Some,
            )
        })
        .collect()
}

/// Case `index` of seed `seed` (`base`: [`base_instances`] of the same
/// seed): its kind and its parameters.
pub fn hostile_instance(
    p: &Problem,
    base: &[Instance],
    seed: u64,
    index: u64,
) -> (&'static str, Instance) {
    let mut rng = Rng::new(seed ^ index.wrapping_mul(0xA24B_AED4_963E_E407));
    let kind = KINDS[rng.below(KINDS.len())];
    let mut inst = base[rng.below(base.len())].clone();
    let nx = p.states;
    match kind {
        "non_finite" => {
            let mut all = entries(&mut inst);
            let n = 1 + rng.below(3);
            for _ in 0..n {
                let i = rng.below(all.len());
                *all[i] = *rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
            }
        }
        "huge" | "tiny" => {
            let scale = if kind == "huge" { 1e300 } else { 1e-300 };
            for v in entries(&mut inst) {
                if rng.chance(0.3) {
                    *v *= scale;
                }
            }
        }
        "singular_phi" | "unstable_phi" | "random_phi" => {
            for phi in &mut inst.phi {
                for (r, row) in phi.iter_mut().enumerate() {
                    for (c, v) in row.iter_mut().enumerate() {
                        *v = match kind {
                            "singular_phi" if r + 1 == nx => 0.0,
                            "singular_phi" => *v,
                            "unstable_phi" => {
                                f64::from(u8::from(r == c)) * 3.0 + 0.5 * rng.normal()
                            }
                            _ => 10.0 * rng.normal(),
                        };
                    }
                }
            }
        }
        "zero_gamma" => inst
            .gamma
            .iter_mut()
            .flatten()
            .flatten()
            .for_each(|v| *v = 0.0),
        "unreachable_b" => {
            let stage = rng.below(inst.b.len().max(1));
            for (j, b) in inst.b.iter_mut().enumerate() {
                if j == stage || rng.chance(0.2) {
                    b.iter_mut().for_each(|v| *v = -1e6 * rng.range(1.0, 10.0));
                }
            }
        }
        "zero_rows" => {
            inst.a.iter_mut().flatten().flatten().for_each(|v| *v = 0.0);
            for b in inst.b.iter_mut().flatten() {
                *b = if rng.chance(0.5) { 1.0 } else { -rng.uniform() };
            }
        }
        "stage_extremes" => {
            // one stage's references, rows and right-hand sides at the extremes
            let stage = rng.below(p.horizon);
            let finite = rng.chance(0.7);
            for v in inst.x_ref[stage].iter_mut().chain(&mut inst.u_ref[stage]) {
                *v = extreme(&mut rng, finite);
            }
            if let Some(b) = inst.b.get_mut(stage) {
                b.iter_mut().for_each(|v| *v = extreme(&mut rng, finite));
            }
            let last = inst.a.len().saturating_sub(1);
            if let Some(a) = inst.a.get_mut(stage.min(last)) {
                a.iter_mut().flatten().for_each(|v| {
                    if rng.chance(0.3) {
                        *v = extreme(&mut rng, finite)
                    }
                });
            }
        }
        _ => {}
    }
    (kind, inst)
}

/// Every number of a solution is finite.
fn finite_solution(o: &Outcome) -> bool {
    let vectors = [
        &o.u,
        &o.x,
        &o.y,
        &o.y_lower,
        &o.y_upper,
        &o.y_rate_lower,
        &o.y_rate_upper,
    ];
    vectors
        .iter()
        .all(|v| v.iter().flatten().all(|x| x.is_finite()))
        && o.objective.is_finite()
}

/// Counts of one kind (or of all).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KindCounts {
    /// Cases run.
    pub cases: u64,
    /// Cases whose solve panicked.
    pub panics: u64,
    /// Solved cases with a NaN or infinity in the solution.
    pub non_finite_solved: u64,
    /// Cases whose InvalidInput status disagreed with the parameters' finiteness.
    pub invalid_input_mismatch: u64,
    /// Cases beyond the iteration bound.
    pub over_iteration_bound: u64,
    /// Status name to count.
    pub statuses: BTreeMap<&'static str, u64>,
    /// Most iterations of a case.
    pub iterations_max: u32,
}

impl KindCounts {
    fn failures(&self) -> u64 {
        self.panics
            + self.non_finite_solved
            + self.invalid_input_mismatch
            + self.over_iteration_bound
    }
}

/// What a fuzz run found.
#[derive(Clone, Debug, Default)]
pub struct FuzzReport {
    /// The family's name.
    pub name: String,
    /// The seed.
    pub seed: u64,
    /// The totals.
    pub total: KindCounts,
    /// Per kind of spoiling.
    pub kinds: BTreeMap<&'static str, KindCounts>,
    /// The first failing cases: (index, kind, what).
    pub first_failures: Vec<(u64, &'static str, String)>,
    /// Wall time (s).
    pub seconds: f64,
}

impl FuzzReport {
    /// No case failed.
    pub fn passed(&self) -> bool {
        self.total.failures() == 0
    }
}

fn status_name(s: Option<Status>) -> &'static str {
    match s {
        Some(Status::Solved) => "solved",
        Some(Status::MaxIterations) => "max_iterations",
        Some(Status::Infeasible) => "infeasible",
        Some(Status::InvalidInput) => "invalid_input",
        Some(Status::Other) | None => "other",
    }
}

/// Runs `cases` hostile cases of seed `seed` through `solver`, calling
/// `progress(done, report)` now and then.
pub fn run(
    p: &Problem,
    solver: &mut dyn GeneratedSolver,
    cases: u64,
    seed: u64,
    progress: &mut dyn FnMut(u64, &FuzzReport),
) -> FuzzReport {
    let start = std::time::Instant::now();
    let mut report = FuzzReport {
        name: p.name.clone(),
        seed,
        ..FuzzReport::default()
    };
    let bound = p.settings.max_iterations;
    let step = (cases / 20).max(1);
    let base = base_instances(p, seed);
    for index in 0..cases {
        let (kind, inst) = hostile_instance(p, &base, seed, index);
        let outcome = catch_unwind(AssertUnwindSafe(|| solver.solve_instance(&inst)));
        // (panicked, non-finite Solved solution, InvalidInput mismatch, over the bound)
        let (status, iterations, failed) = match &outcome {
            Err(_) => ("panic", 0, [true, false, false, false]),
            Ok(o) => {
                let non_finite_params = has_non_finite(&inst);
                let failed = [
                    false,
                    o.status == Some(Status::Solved) && !finite_solution(o),
                    (o.status == Some(Status::InvalidInput)) != non_finite_params,
                    o.iterations > bound,
                ];
                (status_name(o.status), o.iterations, failed)
            }
        };
        for counts in [&mut report.total, report.kinds.entry(kind).or_default()] {
            counts.cases += 1;
            *counts.statuses.entry(status).or_default() += 1;
            counts.iterations_max = counts.iterations_max.max(iterations);
            counts.panics += u64::from(failed[0]);
            counts.non_finite_solved += u64::from(failed[1]);
            counts.invalid_input_mismatch += u64::from(failed[2]);
            counts.over_iteration_bound += u64::from(failed[3]);
        }
        if failed.contains(&true) && report.first_failures.len() < 10 {
            let what = [
                "panicked".to_owned(),
                "non-finite value in a Solved solution".to_owned(),
                format!(
                    "status {status} on parameters finite: {}",
                    !has_non_finite(&inst)
                ),
                format!("{iterations} iterations over the bound {bound}"),
            ];
            let problems: Vec<String> = what
                .into_iter()
                .zip(failed)
                .filter_map(|(w, f)| f.then_some(w))
                .collect();
            report
                .first_failures
                .push((index, kind, problems.join("; ")));
        }
        if (index + 1) % step == 0 || index + 1 == cases {
            report.seconds = start.elapsed().as_secs_f64();
            progress(index + 1, &report);
        }
    }
    report.seconds = start.elapsed().as_secs_f64();
    report
}

impl fmt::Display for FuzzReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "fuzz {}: {} hostile cases (seed {}) in {:.1} s: {} panics, {} non-finite Solved solutions, {} InvalidInput mismatches, {} over the iteration bound",
            self.name, self.total.cases, self.seed, self.seconds, self.total.panics,
            self.total.non_finite_solved, self.total.invalid_input_mismatch, self.total.over_iteration_bound
        )?;
        writeln!(f, "| kind | cases | panics | non-finite solved | InvalidInput mismatch | statuses | max iterations |")?;
        writeln!(f, "|---|---|---|---|---|---|---|")?;
        let rows = KINDS
            .iter()
            .filter_map(|k| self.kinds.get(k).map(|c| (*k, c)))
            .chain([("all", &self.total)]);
        for (kind, c) in rows {
            let statuses: Vec<String> =
                c.statuses.iter().map(|(s, n)| format!("{s} {n}")).collect();
            writeln!(
                f,
                "| {kind} | {} | {} | {} | {} | {} | {} |",
                c.cases,
                c.panics,
                c.non_finite_solved,
                c.invalid_input_mismatch,
                statuses.join(", "),
                c.iterations_max
            )?;
        }
        for (index, kind, what) in &self.first_failures {
            writeln!(f, "case {index} ({kind}): {what}")?;
        }
        Ok(())
    }
}

/// The body of `pvi-codegen fuzz` inside the harness crate: arguments
/// `SPEC CASES SEED`; the report on stdout, progress on stderr. Ok(true)
/// when no case failed.
pub fn fuzz_main(solver: &mut dyn GeneratedSolver, args: &[String]) -> Result<bool, String> {
    let [spec, cases, seed] = args else {
        return Err("harness: expected SPEC CASES SEED".into());
    };
    let p = crate::load(spec).map_err(|e| e.to_string())?;
    let cases: u64 = cases
        .parse()
        .map_err(|_| "harness: CASES must be a number")?;
    let seed: u64 = seed.parse().map_err(|_| "harness: SEED must be a number")?;
    // a panic is counted, not printed a million times
    std::panic::set_hook(Box::new(|_| {}));
    let report = run(&p, solver, cases, seed, &mut |done, r| {
        eprintln!(
            "  fuzz {}: {done} / {cases} cases, {} failing",
            r.name,
            r.total.failures()
        );
    });
    let _ = std::panic::take_hook();
    print!("{report}");
    Ok(report.passed())
}
