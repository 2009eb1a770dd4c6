//! Generated solvers against Clarabel on the same seeded instances, in one run
//! (`cargo bench --bench solvers`). Prints, per family, the medians, p99 and
//! ratios of the generated solver (solve only), Clarabel (solve only) and
//! Clarabel (setup + solve), then the worst case of the Panda solver over
//! 10,000 instances with its iteration histogram, then criterion's own
//! measurements of the three on the Panda family.
//!
//! With `--features osqp` (OSQP 0.6, the C library built by cmake)
//! a second table times OSQP on the same instances, solve only and setup +
//! solve, cold-started, and says how far its objective is from Clarabel's.

use criterion::{black_box, Criterion};
use pvi_codegen::verify::{self, GeneratedSolver, Instance};
use std::time::Instant;

pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);
pvi_codegen::adapt_solver!(Di2d, pvi_generated::di2d);
pvi_codegen::adapt_solver!(BoundedRows, pvi_generated::test_specs::bounded_rows);
pvi_codegen::adapt_solver!(
    FullWeights,
    pvi_generated::test_specs::full_weights_terminal
);
pvi_codegen::adapt_solver!(TimeVarying, pvi_generated::test_specs::time_varying_affine);
pvi_codegen::adapt_solver!(PerStage, pvi_generated::test_specs::per_stage_bounded);
pvi_codegen::adapt_solver!(SoftRows, pvi_generated::test_specs::soft_rows);
pvi_codegen::adapt_solver!(ExtremeWeights, pvi_generated::test_specs::extreme_weights);
pvi_codegen::adapt_solver!(Looped, pvi_generated::test_specs::looped_stagewise);
pvi_codegen::adapt_solver!(Unrolled, pvi_generated::test_specs::unrolled_stagewise);

fn spec(name: &str) -> pvi_codegen::Problem {
    pvi_codegen::load(format!(
        "{}/generated/specs/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("valid spec")
}

fn instances(p: &pvi_codegen::Problem, count: usize, seed: u64) -> Vec<Instance> {
    (0..count)
        .map(|i| {
            let a = verify::feasible_activity(i);
            verify::random_instance(p, seed + i as u64, a)
        })
        .collect()
}

fn stats(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99), v[v.len() - 1])
}

/// Best of three timings per instance (us).
fn time_us(mut f: impl FnMut()) -> f64 {
    (0..3)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e6
        })
        .fold(f64::INFINITY, f64::min)
}

/// OSQP on one instance's QP: equality rows as l = u, inequality rows with l = -inf.
#[cfg(feature = "osqp")]
mod osqp_reference {
    use osqp::{CscMatrix, Problem, Settings, Status};
    use std::borrow::Cow;

    fn csc(m: &pvi_codegen::verify::CscMatrix<f64>) -> CscMatrix<'static> {
        CscMatrix {
            nrows: m.m,
            ncols: m.n,
            indptr: Cow::Owned(m.colptr.clone()),
            indices: Cow::Owned(m.rowval.clone()),
            data: Cow::Owned(m.nzval.clone()),
        }
    }

    pub struct Osqp {
        problem: Problem,
        constant: f64,
    }

    impl Osqp {
        /// Set up with tolerance `eps` (absolute and relative), polishing on,
        /// warm start off (every solve starts cold, as the others do).
        pub fn new(data: &pvi_codegen::verify::QpData, eps: f64) -> Option<Osqp> {
            let lower: Vec<f64> = (0..data.b.len())
                .map(|i| {
                    if i < data.equalities {
                        data.b[i]
                    } else {
                        -f64::INFINITY
                    }
                })
                .collect();
            let settings = Settings::default()
                .verbose(false)
                .eps_abs(eps)
                .eps_rel(eps)
                .polish(true)
                .warm_start(false)
                .max_iter(20_000);
            let problem = Problem::new(
                csc(&data.p),
                &data.q,
                csc(&data.a),
                &lower,
                &data.b,
                &settings,
            )
            .ok()?;
            Some(Osqp {
                problem,
                constant: data.constant,
            })
        }

        /// The objective (constant included) if OSQP says solved.
        pub fn solve(&mut self) -> Option<f64> {
            match self.problem.solve() {
                Status::Solved(s) => Some(s.obj_val() + self.constant),
                _ => None,
            }
        }
    }
}

/// OSQP beside the generated solver on one family: medians, p99 and how
/// close its objective comes to Clarabel's.
#[cfg(feature = "osqp")]
fn osqp_family(name: &str, solver: &mut dyn GeneratedSolver, count: usize, eps: f64) {
    let p = spec(name);
    let insts = instances(&p, count, 77_000);
    let (mut ours, mut solve_only, mut setup_solve, mut errors) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut failed = 0;
    let mut compared = 0;
    for inst in &insts {
        let reference = verify::reference_solve(&p, inst);
        // Only instances Clarabel solves: the families mix in infeasible and non-finite ones.
        if reference.status != Some(verify::Status::Solved) {
            continue;
        }
        compared += 1;
        let data = verify::qp_data(&p, inst);
        let Some(mut qp) = osqp_reference::Osqp::new(&data, eps) else {
            failed += 1;
            continue;
        };
        let Some(objective) = qp.solve() else {
            failed += 1;
            continue;
        };
        errors.push((objective - reference.objective).abs() / reference.objective.abs().max(1.0));
        solve_only.push(time_us(|| {
            black_box(qp.solve());
        }));
        setup_solve.push(time_us(|| {
            let mut q = osqp_reference::Osqp::new(&data, eps).unwrap();
            black_box(q.solve());
        }));
        ours.push(
            (0..3)
                .map(|_| solver.solve_timed(inst).1)
                .fold(f64::INFINITY, f64::min),
        );
    }
    let (o, r, s, e) = (
        stats(&mut ours),
        stats(&mut solve_only),
        stats(&mut setup_solve),
        stats(&mut errors),
    );
    println!(
        "| {name} | {eps:.0e} | {:.1} / {:.1} | {:.1} / {:.1} | {:.1}x | {:.1e} / {:.1e} | {failed} / {compared} |",
        r.0, r.1, s.0, s.1, r.0 / o.0, e.0, e.2
    );
}

fn family(name: &str, solver: &mut dyn GeneratedSolver, count: usize) {
    let p = spec(name);
    let insts = instances(&p, count, 77_000);
    let (mut ours, mut solve_only, mut setup_solve) = (Vec::new(), Vec::new(), Vec::new());
    for inst in &insts {
        ours.push(
            (0..3)
                .map(|_| solver.solve_timed(inst).1)
                .fold(f64::INFINITY, f64::min),
        );
        let mut qp = verify::prepare_reference(&p, inst).expect("finite instance");
        solve_only.push(time_us(|| {
            black_box(qp.solve());
        }));
        setup_solve.push(time_us(|| {
            black_box(verify::reference_solve(&p, inst));
        }));
    }
    let (o, r, s) = (
        stats(&mut ours),
        stats(&mut solve_only),
        stats(&mut setup_solve),
    );
    println!(
        "| {name} | {:.1} / {:.1} | {:.1} / {:.1} | {:.1} / {:.1} | {:.1}x | {:.1}x |",
        o.0,
        o.1,
        r.0,
        r.1,
        s.0,
        s.1,
        r.0 / o.0,
        s.0 / o.0
    );
}

fn main() {
    println!("| family | generated median / p99 [us] | Clarabel solve median / p99 [us] | Clarabel setup+solve median / p99 [us] | solve ratio | setup+solve ratio |");
    println!("|---|---|---|---|---|---|");
    family("panda_pvi.toml", &mut PandaPvi::new(), 600);
    family("di2d.toml", &mut Di2d::new(), 300);
    family("tests/bounded_rows.toml", &mut BoundedRows::new(), 300);
    family(
        "tests/full_weights_terminal.toml",
        &mut FullWeights::new(),
        300,
    );
    family(
        "tests/time_varying_affine.toml",
        &mut TimeVarying::new(),
        300,
    );
    family("tests/per_stage_bounded.toml", &mut PerStage::new(), 300);
    family("tests/soft_rows.toml", &mut SoftRows::new(), 300);
    family(
        "tests/extreme_weights.toml",
        &mut ExtremeWeights::new(),
        300,
    );
    // the same QP twice: stages rolled into loops, and unrolled
    family("tests/looped_stagewise.toml", &mut Looped::new(), 300);
    family("tests/unrolled_stagewise.toml", &mut Unrolled::new(), 300);
    #[cfg(feature = "osqp")]
    {
        println!("\n| family | OSQP eps | OSQP solve median / p99 [us] | OSQP setup+solve median / p99 [us] | OSQP solve / generated | objective error vs Clarabel median / max | not solved (of those Clarabel solves) |");
        println!("|---|---|---|---|---|---|---|");
        for eps in [1e-5, 1e-7] {
            osqp_family("panda_pvi.toml", &mut PandaPvi::new(), 300, eps);
            osqp_family("tests/bounded_rows.toml", &mut BoundedRows::new(), 200, eps);
        }
    }

    // Determinism of the Panda solver over 10,000 instances.
    let p = spec("panda_pvi.toml");
    let mut s = PandaPvi::new();
    let (mut times, mut histogram) = (Vec::new(), std::collections::BTreeMap::new());
    for inst in instances(&p, 10_000, 500_000) {
        let (o, us) = s.solve_timed(&inst);
        times.push(us);
        *histogram.entry(o.iterations).or_insert(0usize) += 1;
    }
    let (median, p99, max) = stats(&mut times);
    let p999 = times[((times.len() - 1) as f64 * 0.999) as usize];
    println!("\npanda_pvi over 10,000 instances: median {median:.1} us, p99 {p99:.1} us, p99.9 {p999:.1} us, max {max:.1} us (max / median {:.2})", max / median);
    println!("iterations: {histogram:?}");

    // criterion's view of the same three on the Panda family.
    let insts = instances(&p, 64, 77_000);
    let mut c = Criterion::default().configure_from_args().sample_size(30);
    let mut g = PandaPvi::new();
    let params: Vec<pvi_generated::panda_pvi::Params> =
        insts.iter().map(|i| g.params(i).clone()).collect();
    let mut k = 0;
    c.bench_function("panda_pvi/generated", |b| {
        b.iter(|| {
            k = (k + 1) % params.len();
            black_box(g.solver().solve(black_box(&params[k])).info.iterations)
        })
    });
    let mut prepared: Vec<_> = insts
        .iter()
        .map(|i| verify::prepare_reference(&p, i).unwrap())
        .collect();
    c.bench_function("panda_pvi/clarabel_solve", |b| {
        b.iter(|| {
            k = (k + 1) % prepared.len();
            black_box(prepared[k].solve().iterations)
        })
    });
    c.bench_function("panda_pvi/clarabel_setup_and_solve", |b| {
        b.iter(|| {
            k = (k + 1) % insts.len();
            black_box(verify::reference_solve(&p, &insts[k]).iterations)
        })
    });
    c.final_summary();
}
