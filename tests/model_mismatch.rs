//! Model mismatch: the plant runs the alternative inertial set of
//! panda.toml (about 18 % lighter) while the controller keeps the primary
//! one. The safety distance must hold in the paper's Panda scenarios; the
//! metrics' shifts are printed (`--nocapture`) for docs/faults.md.

use pvi::panda::InertialSet;
use pvi::sim::report::metrics;
use pvi::sim::scenario::{Robot, BUILT_IN};
use pvi::sim::{run, Scenario};

#[test]
fn the_safety_distance_holds_with_the_lighter_plant() {
    for (id, _) in BUILT_IN {
        let matched = Scenario::load(id).unwrap();
        if matched.robot != Robot::Panda {
            continue;
        }
        let mut mismatched = matched.clone();
        mismatched.inertials = InertialSet::Alternative;
        let a = metrics(&matched, &run(&matched).unwrap());
        let b = metrics(&mismatched, &run(&mismatched).unwrap());
        println!(
            "{id}: d_min {:.4} -> {:.4} m, t_dur {:.2} -> {:.2} s, mae {:.4} -> {:.4} m, final_error {:.4} -> {:.4} m, min_h {:.2e} -> {:.2e}",
            a.d_min, b.d_min, a.t_dur, b.t_dur, a.mae_position, b.mae_position, a.final_error, b.final_error, a.min_h, b.min_h
        );
        let radius = matched
            .obstacles
            .iter()
            .map(|o| o.radius)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(
            b.violations, 0,
            "{id}: closer than D_s - 1 mm with the lighter plant"
        );
        assert!(b.d_min >= radius - 1e-3, "{id}: d_min {}", b.d_min);
        assert!(b.min_h >= -1e-6, "{id}: h reached {:e}", b.min_h);
        assert_eq!(b.non_finite_outputs, 0);
    }
}
