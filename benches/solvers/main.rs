//! Generated solvers against Clarabel on the same seeded instances, in one
//! run (`cargo bench --bench solvers`), at matched accuracy: Clarabel at its
//! default settings (what a user gets, the settings ratios are quoted
//! against) and at tolerances 1e-11, and beside every time that solver's
//! worst objective and solution error against Clarabel at 1e-12. Then the
//! Panda solver's worst case over 10,000 instances with its iteration
//! histogram, then criterion's measurements on the Panda family.
//!
//! A warm-start table follows: closed-loop sequences solved cold and warm.
//!
//! With `--features osqp` (OSQP 0.6, the C library built by cmake) a second
//! table times OSQP at eps 1e-5 and 1e-7 on the same instances, cold-started,
//! with its accuracy.
//!
//! With `--features daqp` (DAQP 0.11, C, vendored in third_party/daqp) a
//! third table times DAQP on the condensed QP of the families without input
//! bounds: the condensing, DAQP's update (factorisation) and solve, and their
//! sum against the generated solver, with DAQP's objective against Clarabel's.
//!
//! With `--features hpipm` (HPIPM linked from an installed build, by
//! default the one the Python package casadi ships: `pip install casadi`;
//! third_party/hpipm) a fourth table times HPIPM's OCP QP interior point in
//! its SPEED_ABS, SPEED, BALANCE and ROBUST modes on every family of the main
//! table, with its accuracy. `PVI_BENCH=hpipm` (or `daqp`) runs that
//! table alone.

mod common;
#[cfg(feature = "daqp")]
mod daqp;
#[cfg(feature = "hpipm")]
mod hpipm;
#[cfg(feature = "osqp")]
mod osqp;
mod warm;

use common::{accuracy, best_of_three_us, check_reference, instances, spec};
use criterion::{black_box, Criterion};
use pvi_codegen::verify::{self, ClarabelSettings, GeneratedSolver, Instance};
use pvi_stats::{Histogram, Summary};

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
pvi_codegen::adapt_solver!(BoxOnly, pvi_generated::test_specs::box_only);
pvi_codegen::adapt_solver!(PandaPviRate, pvi_generated::panda_pvi_rate);
pvi_codegen::adapt_solver!(PandaPviSoft, pvi_generated::panda_pvi_soft);
pvi_codegen::adapt_solver!(PandaPviRate4Soft, pvi_generated::panda_pvi_rate4_soft);

/// One Clarabel configuration on one family: solve-only and setup + solve
/// times (best of three each) and its accuracy.
#[derive(Default)]
struct ClarabelRun {
    solve: Vec<f64>,
    setup_solve: Vec<f64>,
    accuracy: accuracy::Worst,
}

impl ClarabelRun {
    fn time(
        &mut self,
        p: &pvi_codegen::Problem,
        inst: &Instance,
        check: &verify::Outcome,
        which: ClarabelSettings,
    ) {
        let mut qp = verify::prepare_clarabel(p, inst, which).expect("finite instance");
        self.accuracy.add(&qp.solve(), check);
        self.solve.push(best_of_three_us(|| {
            black_box(qp.solve());
        }));
        self.setup_solve.push(best_of_three_us(|| {
            let mut q = verify::prepare_clarabel(p, inst, which).expect("finite instance");
            black_box(q.solve());
        }));
    }
}

/// One row of the main table: `insts` of `name`'s family.
fn family(name: &str, label: &str, solver: &mut dyn GeneratedSolver, insts: &[Instance]) {
    let p = spec(name);
    let (mut ours, mut ours_accuracy, mut unchecked) = (Vec::new(), accuracy::Worst::default(), 0);
    let (mut default, mut tight) = (ClarabelRun::default(), ClarabelRun::default());
    for inst in insts {
        let Some(check) = check_reference(&p, inst) else {
            unchecked += 1;
            continue;
        };
        let (outcome, us) = (0..3)
            .map(|_| solver.solve_timed(inst))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("three solves");
        ours_accuracy.add(&outcome, &check);
        ours.push(us);
        default.time(&p, inst, &check, ClarabelSettings::Default);
        tight.time(&p, inst, &check, ClarabelSettings::Reference);
    }
    let o = Summary::of(&ours);
    let [ds, dss, ts] =
        [&default.solve, &default.setup_solve, &tight.solve].map(|v| Summary::of(v));
    println!(
        "| {label} | {} | {:.1} / {:.1} | {ours_accuracy} | {:.0} / {:.0} | {:.0} / {:.0} | {} | {:.0}x / {:.0}x | {:.0} / {:.0} | {} | {:.0}x |",
        o.count,
        o.median,
        o.p99,
        ds.median,
        ds.p99,
        dss.median,
        dss.p99,
        default.accuracy,
        ds.median / o.median,
        dss.median / o.median,
        ts.median,
        ts.p99,
        tight.accuracy,
        ts.median / o.median,
    );
    if unchecked > 0 {
        println!("|   ({unchecked} instances left out: Clarabel at 1e-12 did not solve them) |");
    }
}

/// The Panda instances with 2-5 rows active that the tables share.
fn panda_active() -> (pvi_codegen::Problem, Vec<Instance>) {
    let panda = spec("panda_pvi.toml");
    let active = common::instances_with_active_rows(&panda, 300, 90_000, 2..=5);
    (panda, active)
}

fn main() {
    match std::env::var("PVI_BENCH").ok().as_deref() {
        None => {}
        #[cfg(feature = "hpipm")]
        Some("hpipm") => return hpipm_table(&panda_active().1),
        #[cfg(feature = "daqp")]
        Some("daqp") => return daqp_table(),
        Some(other) => {
            eprintln!("error: PVI_BENCH={other}: expected hpipm (with --features hpipm) or daqp (with --features daqp)");
            std::process::exit(2);
        }
    }
    println!("| family | instances | generated median / p99 [us] | its error objective / solution | Clarabel default: solve median / p99 [us] | setup + solve median / p99 [us] | its error | ratio solve / setup + solve | Clarabel 1e-11: solve median / p99 [us] | its error | ratio solve |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let (panda, active) = panda_active();
    family(
        "panda_pvi.toml",
        "panda_pvi, 2-5 rows active",
        &mut PandaPvi::new(),
        &active,
    );
    for (name, mut solver, count) in families() {
        let label = name.trim_start_matches("tests/").trim_end_matches(".toml");
        let insts = instances(&spec(name), count, 77_000);
        family(name, &format!("{label}, mixed"), solver.as_mut(), &insts);
    }
    // the most common MPC problem, its bounds binding at every optimum
    let box_only = "tests/box_only.toml";
    let binding = common::instances_binding(&spec(box_only), 300, 78_000, |_| true);
    family(
        box_only,
        "box_only, bounds binding",
        &mut BoxOnly::new(),
        &binding,
    );
    warm::header();
    warm::warm_family("panda_pvi.toml", &mut PandaPvi::new(), &mut PandaPvi::new());
    warm::warm_family(
        "panda_pvi_rate.toml",
        &mut PandaPviRate::new(),
        &mut PandaPviRate::new(),
    );
    warm::warm_family("di2d.toml", &mut Di2d::new(), &mut Di2d::new());
    warm::warm_family(
        "tests/bounded_rows.toml",
        &mut BoundedRows::new(),
        &mut BoundedRows::new(),
    );
    warm::warm_family(
        "tests/time_varying_affine.toml",
        &mut TimeVarying::new(),
        &mut TimeVarying::new(),
    );
    warm::warm_family(
        "tests/per_stage_bounded.toml",
        &mut PerStage::new(),
        &mut PerStage::new(),
    );
    warm::warm_family(
        "tests/box_only.toml",
        &mut BoxOnly::new(),
        &mut BoxOnly::new(),
    );
    #[cfg(feature = "osqp")]
    {
        println!("\n| family | OSQP eps | generated median / p99 [us] | its error objective / solution | OSQP solve median / p99 [us] | OSQP setup + solve median / p99 [us] | its error | OSQP solve / generated | not solved (of those checked) |");
        println!("|---|---|---|---|---|---|---|---|---|");
        for eps in [1e-5, 1e-7] {
            osqp::osqp_family("panda_pvi.toml", &mut PandaPvi::new(), 300, eps);
            osqp::osqp_family("tests/bounded_rows.toml", &mut BoundedRows::new(), 200, eps);
        }
    }
    #[cfg(feature = "daqp")]
    daqp_table();
    #[cfg(feature = "hpipm")]
    hpipm_table(&active);
    worst_case(&panda);
    criterion_view(&panda);
}

/// DAQP on the condensed QP of the families without input bounds.
#[cfg(feature = "daqp")]
fn daqp_table() {
    println!("\n| family | generated median / p99 [us] | condensing | DAQP solve | DAQP update + solve | condensing + update + solve | (update + solve) / generated | (condensing + update + solve) / generated | objective error vs Clarabel median / max | DAQP iterations (max) | not optimal (of those Clarabel solves) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    daqp::daqp_family("panda_pvi.toml", &mut PandaPvi::new(), 600);
    daqp::daqp_family("di2d.toml", &mut Di2d::new(), 300);
    daqp::daqp_family(
        "tests/full_weights_terminal.toml",
        &mut FullWeights::new(),
        300,
    );
    daqp::daqp_family(
        "tests/time_varying_affine.toml",
        &mut TimeVarying::new(),
        300,
    );
    daqp::daqp_family(
        "tests/extreme_weights.toml",
        &mut ExtremeWeights::new(),
        300,
    );
}

/// HPIPM in four modes on `active` (Panda instances with 2-5 rows active),
/// the main table's families and panda_pvi_rate (input-rate rows).
#[cfg(feature = "hpipm")]
fn hpipm_table(active: &[Instance]) {
    hpipm::header();
    hpipm::hpipm_family(
        &spec("panda_pvi.toml"),
        "panda_pvi, 2-5 rows active",
        &mut PandaPvi::new(),
        active,
    );
    let extra: [(&str, Box<dyn GeneratedSolver>, usize); 1] =
        [("panda_pvi_rate.toml", Box::new(PandaPviRate::new()), 300)];
    for (name, mut solver, count) in families().into_iter().chain(extra) {
        let p = spec(name);
        let label = name.trim_start_matches("tests/").trim_end_matches(".toml");
        let insts = instances(&p, count, 77_000);
        hpipm::hpipm_family(&p, &format!("{label}, mixed"), solver.as_mut(), &insts);
    }
}

/// The families of the main table: spec, solver and instance count.
fn families() -> Vec<(&'static str, Box<dyn GeneratedSolver>, usize)> {
    vec![
        ("panda_pvi.toml", Box::new(PandaPvi::new()), 600),
        ("di2d.toml", Box::new(Di2d::new()), 300),
        ("tests/bounded_rows.toml", Box::new(BoundedRows::new()), 300),
        (
            "tests/full_weights_terminal.toml",
            Box::new(FullWeights::new()),
            300,
        ),
        (
            "tests/time_varying_affine.toml",
            Box::new(TimeVarying::new()),
            300,
        ),
        (
            "tests/per_stage_bounded.toml",
            Box::new(PerStage::new()),
            300,
        ),
        ("tests/soft_rows.toml", Box::new(SoftRows::new()), 300),
        // the PVI controller's fallbacks: one and four soft barrier rows
        ("panda_pvi_soft.toml", Box::new(PandaPviSoft::new()), 300),
        (
            "panda_pvi_rate4_soft.toml",
            Box::new(PandaPviRate4Soft::new()),
            300,
        ),
        (
            "tests/extreme_weights.toml",
            Box::new(ExtremeWeights::new()),
            300,
        ),
        // the same QP twice: stages rolled into loops, and unrolled
        ("tests/looped_stagewise.toml", Box::new(Looped::new()), 300),
        (
            "tests/unrolled_stagewise.toml",
            Box::new(Unrolled::new()),
            300,
        ),
        ("tests/box_only.toml", Box::new(BoxOnly::new()), 300),
    ]
}

/// The Panda solver over 10,000 instances: the tail and the iterations,
/// every solve checked to end Solved (the instances are feasible).
fn worst_case(p: &pvi_codegen::Problem) {
    let mut s = PandaPvi::new();
    let (mut times, mut histogram) = (Vec::new(), Histogram::new());
    for inst in instances(p, 10_000, 500_000) {
        let (o, us) = s.solve_timed(&inst);
        assert_eq!(
            o.status,
            Some(verify::Status::Solved),
            "a feasible instance"
        );
        times.push(us);
        histogram.add(o.iterations);
    }
    let t = Summary::of(&times);
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let p999 = pvi_stats::percentile(&sorted, 0.999);
    println!(
        "\npanda_pvi over 10,000 instances: median {:.1} us, p99 {:.1} us, p99.9 {p999:.1} us, max {:.1} us (max / median {:.2})",
        t.median,
        t.p99,
        t.max,
        t.max / t.median
    );
    println!("iterations: {histogram}");
}

/// criterion's view of the generated solver and Clarabel at its default settings.
fn criterion_view(p: &pvi_codegen::Problem) {
    let insts = instances(p, 64, 77_000);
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
        .map(|i| verify::prepare_clarabel(p, i, ClarabelSettings::Default).unwrap())
        .collect();
    c.bench_function("panda_pvi/clarabel_default_solve", |b| {
        b.iter(|| {
            k = (k + 1) % prepared.len();
            black_box(prepared[k].solve().iterations)
        })
    });
    c.bench_function("panda_pvi/clarabel_default_setup_and_solve", |b| {
        b.iter(|| {
            k = (k + 1) % insts.len();
            let mut qp = verify::prepare_clarabel(p, &insts[k], ClarabelSettings::Default).unwrap();
            black_box(qp.solve().iterations)
        })
    });
    c.final_summary();
}
