//! Runs of many instances and their report; the harness binary's entry.

use super::*;
use pvi_stats::median;
use std::io::IsTerminal as _;

/// Aggregate of a run over many instances.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Instances run.
    pub instances: usize,
    /// Instances that agree with the reference.
    pub agreed: usize,
    /// The largest relative objective difference among solved instances.
    pub worst_objective: f64,
    /// The largest relative solution difference among solved instances.
    pub worst_solution: f64,
    /// The largest relative multiplier difference among solved instances.
    pub worst_multiplier: f64,
    /// Of our solutions alone: the largest min(multiplier, slack) and the
    /// largest violation of a row or bound, relative.
    pub worst_complementarity: f64,
    /// (see `worst_complementarity`)
    pub worst_violation: f64,
    /// Most iterations of a solve that agreed.
    pub max_iterations_solved: u32,
    /// iterations -> count, over instances solved by both.
    pub iteration_histogram: pvi_stats::Histogram,
    /// (our status, reference status) -> count.
    pub statuses: std::collections::BTreeMap<String, usize>,
    /// (instance index, reason) of the first disagreements (at most 20).
    pub disagreements: Vec<(usize, String)>,
    /// Disagreements where the generated solver hit its iteration bound
    /// while the reference solved or proved infeasibility (a failure,
    /// reported apart from the wrong answers).
    pub stalled: usize,
    /// Instances the reference could not settle (neither solved nor proved
    /// infeasible): they verify nothing, and do not count as agreed.
    pub inconclusive: usize,
    /// Solved instances whose optimum is degenerate and whose multipliers
    /// differed from the reference's: compared through stationarity instead.
    pub degenerate: usize,
    /// Solved instances whose multipliers differed from both references'
    /// and were accepted on their own optimality conditions.
    pub certified: usize,
    /// Solved instances whose solution differed from both references' and
    /// was accepted on its own optimality conditions.
    pub solution_certified: usize,
    /// Instances ours reported Infeasible by the infeasibility radius where
    /// the reference's optimum has an entry beyond it.
    pub beyond_radius: usize,
    /// Generated solver time per instance (us, `solve` alone).
    pub ours_us: Vec<f64>,
    /// Clarabel setup + solve time per instance at the reference's tolerances (us).
    pub reference_us: Vec<f64>,
    /// Clarabel setup + solve time at its default settings (us), and the
    /// largest relative distance of its solutions from the reference's.
    pub default_us: Vec<f64>,
    /// How far Clarabel at its default settings came from the reference (relative solution distance, worst case).
    pub default_solution_error: f64,
    /// What the instances exercised.
    pub coverage: Coverage,
}

impl Report {
    /// Counts one instance's comparison.
    pub fn add(&mut self, index: usize, c: &Comparison) {
        self.instances += 1;
        *self
            .statuses
            .entry(format!("{:?}/{:?}", c.ours, c.reference))
            .or_default() += 1;
        match &c.disagreement {
            None => self.agreed += 1,
            Some(reason) => {
                if c.inconclusive {
                    self.inconclusive += 1;
                } else if c.ours == Status::MaxIterations {
                    self.stalled += 1;
                }
                if self.disagreements.len() < 20 {
                    self.disagreements.push((index, reason.clone()));
                }
            }
        }
        self.beyond_radius += usize::from(c.beyond_radius);
        if c.ours == Status::Solved && c.reference == Status::Solved {
            self.worst_objective = self.worst_objective.max(c.objective_error);
            self.worst_solution = self.worst_solution.max(c.solution_error);
            self.worst_multiplier = self.worst_multiplier.max(c.multiplier_error);
            self.worst_complementarity = self.worst_complementarity.max(c.complementarity_error);
            self.worst_violation = self.worst_violation.max(c.violation);
            self.max_iterations_solved = self.max_iterations_solved.max(c.iterations);
            self.iteration_histogram.add(c.iterations);
            self.degenerate += usize::from(c.degenerate);
            self.certified += usize::from(c.certified);
            self.solution_certified += usize::from(c.solution_certified);
        }
    }

    /// Every instance agreed: no wrong answer, no stall, no unsettled reference.
    pub fn all_agree(&self) -> bool {
        self.agreed == self.instances
    }

    /// Disagreements other than hitting the iteration bound or an
    /// inconclusive reference: a wrong status, an inaccurate solution, a NaN.
    pub fn wrong_answers(&self) -> usize {
        self.instances - self.agreed - self.stalled - self.inconclusive
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "instances agreed: {} / {} ({} stalled at the iteration bound, {} wrong answers, {} the reference could not settle)",
            self.agreed,
            self.instances,
            self.stalled,
            self.wrong_answers(),
            self.inconclusive
        )?;
        writeln!(
            f,
            "worst relative differences: objective {:.2e}, solution {:.2e}, multipliers {:.2e}; \
             our complementarity {:.2e}, our violation {:.2e}",
            self.worst_objective,
            self.worst_solution,
            self.worst_multiplier,
            self.worst_complementarity,
            self.worst_violation
        )?;
        let statuses: Vec<String> = self
            .statuses
            .iter()
            .map(|(k, v)| format!("{k}: {v}"))
            .collect();
        writeln!(f, "statuses (ours/reference): {}", statuses.join(", "))?;
        if self.degenerate > 0 {
            writeln!(
                f,
                "degenerate optima (dependent active rows, multipliers not unique): {}, their multipliers compared through stationarity",
                self.degenerate
            )?;
        }
        if self.certified > 0 {
            writeln!(
                f,
                "ill-determined multipliers (both references differ from ours; our KKT residual at most the 1e-12 reference's): {}",
                self.certified
            )?;
        }
        if self.beyond_radius > 0 {
            writeln!(
                f,
                "infeasible beyond the radius (the reference's optimum has an entry of solver.infeasibility_radius or more): {}",
                self.beyond_radius
            )?;
        }
        if self.solution_certified > 0 {
            writeln!(
                f,
                "ill-determined solutions (both references differ from ours; ours feasible to 1e-8, our KKT residual at most the 1e-12 reference's): {}",
                self.solution_certified
            )?;
        }
        writeln!(f, "{}", self.coverage)?;
        if let Some(weak) = self.coverage.weakness() {
            writeln!(f, "warning: {weak}")?;
        }
        writeln!(
            f,
            "iterations (solved): max {}; histogram {}",
            self.max_iterations_solved, self.iteration_histogram
        )?;
        let (ours, reference) = (median(&self.ours_us), median(&self.reference_us));
        let default = median(&self.default_us);
        writeln!(
            f,
            "median time per instance: generated {ours:.1} us (solution within {:.1e} of the reference); Clarabel at its default settings (setup + solve) {default:.1} us, ratio {:.1} (its solution within {:.1e}); Clarabel at tolerances 1e-11 (the reference) {reference:.1} us, ratio {:.1}",
            self.worst_solution,
            default / ours,
            self.default_solution_error,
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
/// Instance `i` uses seed `seed + i` and aims at [`target_for`]`(p, i)`
/// ([`targeted_instance`]).
pub fn run(
    p: &Problem,
    solver: &mut dyn GeneratedSolver,
    count: usize,
    seed: u64,
    bars: &Bars,
) -> Report {
    run_instances(p, solver, targeted(p, count, seed), bars, &mut |_, _| {})
}

/// The `count` targeted instances from `seed` on, with their activity class.
pub fn targeted(
    p: &Problem,
    count: usize,
    seed: u64,
) -> impl Iterator<Item = (Activity, Instance)> + '_ {
    (0..count).map(move |i| {
        let target = target_for(p, i);
        let (activity, inst, _) = targeted_instance(p, seed.wrapping_add(i as u64), target);
        (activity, inst)
    })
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
    let mut report = Report {
        coverage: Coverage::new(p),
        ..Default::default()
    };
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
        if let Some(r) = reference
            .as_ref()
            .filter(|r| r.status == Some(Status::Solved))
        {
            let start = std::time::Instant::now();
            let default =
                prepare_clarabel(p, &inst, ClarabelSettings::Default).map(|mut q| q.solve());
            report.default_us.push(start.elapsed().as_secs_f64() * 1e6);
            if let Some(d) = default.filter(|d| d.status == Some(Status::Solved)) {
                report.default_solution_error =
                    report.default_solution_error.max(solution_distance(&d, r));
            }
        }
        let c = compare(p, &inst, activity, &ours, reference.as_ref(), bars);
        report.add(i, &c);
        report
            .coverage
            .add(p, activity, &inst, reference.as_ref(), ours.iterations);
        progress(i + 1, &report);
    }
    report
}

/// ||(u, x) - (u, x)_ref||_inf relative to max(1, ||(u, x)_ref||_inf).
pub fn solution_distance(a: &Outcome, r: &Outcome) -> f64 {
    let flat = |o: &Outcome| -> Vec<f64> { o.u.iter().chain(&o.x).flatten().copied().collect() };
    let (a, r) = (flat(a), flat(r));
    let scale = r.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(&r)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// How a verify run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Every instance agreed, and the run exercised what the spec has.
    Passed,
    /// Some instance disagreed with the reference.
    Disagreed,
    /// Every instance agreed, but no feasible instance exercised a kind of
    /// constraint the spec has (see the coverage lines).
    Weak,
}

/// The body of `pvi-codegen verify`, run inside the harness crate that holds
/// the generated solver: arguments `SPEC COUNT SEED [PARAMS] [--allow-weak]`;
/// progress on stderr, the report on stdout. A weak run is `Weak` unless
/// `--allow-weak` is given.
pub fn harness_main(solver: &mut dyn GeneratedSolver, args: &[String]) -> Result<Verdict, String> {
    let allow_weak = args.iter().any(|a| a == "--allow-weak");
    let args: Vec<String> = args
        .iter()
        .filter(|a| *a != "--allow-weak")
        .cloned()
        .collect();
    let [spec, count, seed, rest @ ..] = args.as_slice() else {
        return Err("harness: expected SPEC COUNT SEED [PARAMS] [--allow-weak]".into());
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
        None => targeted(&p, count, seed).collect(),
    };
    let total = instances.len();
    let step = (total / 10).max(1);
    let report = run_instances(
        &p,
        solver,
        instances.into_iter(),
        &Bars::for_family(&p),
        &mut |done, r| {
            // the harness's standard error is the command's: a terminal, or a log
            if (done % step == 0 || done == total) && std::io::stderr().is_terminal() {
                eprintln!(
                    "  {done} / {total} instances, {} disagreeing",
                    r.instances - r.agreed
                );
            }
        },
    );
    print!("{report}");
    if !report.all_agree() {
        return Ok(Verdict::Disagreed);
    }
    match report.coverage.weakness() {
        Some(weak) if !allow_weak => {
            eprintln!("warning: {weak} (pass --allow-weak to accept it)");
            Ok(Verdict::Weak)
        }
        _ => Ok(Verdict::Passed),
    }
}
