//! `solver.infeasibility_radius` on the controller's Panda family (1e3 in
//! generated/specs/panda_pvi.toml). The family has no input bounds, so rows
//! pushed out to -1e6 leave the problem feasible, but only with inputs of
//! that size: the interior point used to run to its bound on most such
//! instances (docs/campaign.md, the fuzzer's unreachable_b). With the radius
//! each one ends Infeasible within the bound, and Clarabel, given the same
//! instance with every input boxed to the radius, confirms that no plan
//! lies inside it. Instances feasible near the origin are solved as before.

use pvi_codegen::verify::{self, Activity, Bars, GeneratedSolver, Status};
use pvi_codegen::InputBounds;

pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);

fn panda_pvi() -> pvi_codegen::Problem {
    pvi_codegen::load(format!(
        "{}/generated/specs/panda_pvi.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

#[test]
fn instances_feasible_only_beyond_the_radius_end_infeasible() {
    let p = panda_pvi();
    let radius = p.settings.infeasibility_radius.expect("the spec names one");
    let mut boxed = p.clone();
    boxed.input_bounds = Some(InputBounds {
        lower: vec![-radius; p.inputs],
        upper: vec![radius; p.inputs],
    });
    let mut solver = PandaPvi::new();
    let mut rng = verify::Rng::new(83);
    let mut infeasible = 0;
    let cases = 60;
    for i in 0..cases {
        let mut inst = verify::random_instance(&p, 83_000 + i, Activity::Some);
        let stage = rng.below(p.horizon);
        for (j, b) in inst.b.iter_mut().enumerate() {
            if j == stage || rng.chance(0.2) {
                b.iter_mut().for_each(|v| *v = -1e6 * rng.range(1.0, 10.0));
            }
        }
        let ours = solver.solve_instance(&inst);
        assert!(
            matches!(ours.status, Some(Status::Infeasible | Status::Solved)),
            "instance {i}: {:?} after {} iterations",
            ours.status,
            ours.iterations
        );
        if ours.status == Some(Status::Infeasible) {
            infeasible += 1;
            // the claim, checked by another solver: no plan inside the radius
            let inside = verify::reference_solve(&boxed, &inst);
            assert_eq!(inside.status, Some(Status::Infeasible), "instance {i}");
        } else {
            // a far optimum, found (by the finish): the radius only ever says Infeasible
            let largest = ours.u.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(largest > radius, "instance {i}: solved at {largest:e}");
        }
    }
    assert!(
        infeasible >= cases / 2,
        "{infeasible} of {cases} infeasible"
    );
}

#[test]
fn instances_feasible_inside_the_radius_are_solved() {
    let p = panda_pvi();
    let mut solver = PandaPvi::new();
    for i in 0..60u64 {
        let activity = verify::feasible_activity(i as usize);
        let inst = verify::random_instance(&p, 82_000 + i, activity);
        let ours = solver.solve_instance(&inst);
        let reference = verify::reference_solve(&p, &inst);
        let c = verify::compare(
            &p,
            &inst,
            activity,
            &ours,
            Some(&reference),
            &Bars::default(),
        );
        assert_eq!(ours.status, Some(Status::Solved), "instance {i}");
        assert!(
            !c.beyond_radius && c.disagreement.is_none(),
            "instance {i}: {c:?}"
        );
    }
}
