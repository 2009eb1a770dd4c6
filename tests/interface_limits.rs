//! The robot interface's limits in the loop (docs/franka.md): in every
//! Panda scenario, built-in and fault, the controller alone keeps each
//! joint command's rate within libfranka's 1000 N m/s and the torques within
//! their effort limits (the interface's limiter off), the interface's
//! limiter, on, never cuts in, and the safety distance holds either way.

use pvi::sim::report::metrics;
use pvi::sim::scenario::{Robot, BUILT_IN};
use pvi::sim::{run, Scenario};

/// The obstacle of this fault jumps inside the safety distance: D_s is
/// broken by the scenario, not the controller (tests/faults.rs checks the exit).
const FORCED_VIOLATION: &str = "fault-obstacle-jump";

fn panda_scenarios() -> Vec<Scenario> {
    let mut out: Vec<Scenario> = BUILT_IN
        .iter()
        .map(|(id, _)| Scenario::load(id).expect("built-in"))
        .filter(|s| s.robot == Robot::Panda)
        .collect();
    let faults = format!("{}/scenarios/faults", env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(&faults)
        .expect("scenarios/faults")
        .map(|e| e.expect("entry").path())
        .collect();
    files.sort();
    for path in files {
        out.push(Scenario::load(path.to_str().expect("utf-8")).expect("fault scenario"));
    }
    out
}

fn check(limit_rate: bool) {
    for mut s in panda_scenarios() {
        s.interface_limit_rate = limit_rate;
        let r = run(&s).expect("runs");
        let m = metrics(&s, &r);
        println!(
            "{} (limiter {}): tau_rate_max {:.1} N m/s, effort ratio {:.3}, interface cut in {}, d_min {:.4}, violations {}, faults {:?}",
            s.id, limit_rate, m.tau_rate_max, m.effort_ratio_max, m.rate_limited_ticks, m.d_min, m.violations, m.fault_ticks
        );
        assert!(m.tau_rate_max <= 1000.0, "{}: {}", s.id, m.tau_rate_max);
        assert!(
            m.effort_ratio_max <= 1.0 + 1e-12,
            "{}: {}",
            s.id,
            m.effort_ratio_max
        );
        assert_eq!(m.rate_limited_ticks, 0, "{}: the interface cut in", s.id);
        if s.id != FORCED_VIOLATION {
            assert_eq!(m.violations, 0, "{}: closer than D_s - 1 mm", s.id);
        }
        // what the arm received is what was commanded
        for x in &r.samples {
            for i in 0..6 {
                assert!(
                    (x.tau_applied[i] - x.tau[i]).abs() <= 1e-12,
                    "{} t = {}",
                    s.id,
                    x.t
                );
            }
        }
    }
}

#[test]
fn the_controller_alone_keeps_the_rate_and_the_safety_distance() {
    check(false);
}

#[test]
fn with_the_limiter_on_the_interface_never_cuts_in() {
    check(true);
}

#[test]
fn the_paper_controller_breaks_the_rate_and_the_limiter_then_cuts_in() {
    // torque_rate_limit = 0: the paper's QP, no ramp, no clamp
    let mut s = Scenario::load("force-pred").unwrap();
    s.torque_rate_limit = 0.0;
    let m = metrics(&s, &run(&s).unwrap());
    println!(
        "force-pred, paper controller: tau_rate_max {:.0}, interface cut in {}, d_min {:.4}",
        m.tau_rate_max, m.rate_limited_ticks, m.d_min
    );
    assert!(m.tau_rate_max > 1000.0, "{}", m.tau_rate_max);
    assert!(m.rate_limited_ticks > 0);
}
