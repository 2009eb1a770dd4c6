//! The controller under faults: sensor noise, a frozen force
//! sensor, an obstacle jumping inside the safety distance, and the arm
//! driven towards a singularity (scenarios in `scenarios/faults/`). In every
//! case: no NaN, no torque beyond the effort limits, the fault reported, and
//! the safety distance kept wherever the problem allows it.

use nalgebra::{SVector, Vector3, Vector6};
use pvi::panda::{MomentumObserver, Panda};
use pvi::qp::{MpcQp, PandaPviSafeQp, QpStatus};
use pvi::sim::metrics::Metrics;
use pvi::sim::report::metrics;
use pvi::sim::{run, Plant, RunResult, Scenario};

fn run_fault(file: &str) -> (Scenario, RunResult, Metrics) {
    let path = format!("{}/scenarios/faults/{file}", env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&path).expect("fault scenario parses");
    let r = run(&s).expect("runs without the plant diverging");
    let m = metrics(&s, &r);
    println!("{file}: {}", serde_json::to_string(&m).unwrap());
    (s, r, m)
}

/// No NaN, and every joint within its own effort limit (panda.toml) at
/// every tick: joints 5-7 have 12 N m, not the 87 of joints 1-4.
fn assert_outputs_sane(m: &Metrics) {
    assert_eq!(m.non_finite_outputs, 0, "{}: NaN or infinite torque", m.id);
    assert!(
        m.effort_ratio_max <= 1.0 + 1e-12,
        "{}: a joint at {} of its effort limit",
        m.id,
        m.effort_ratio_max
    );
}

#[test]
fn sensor_noise_keeps_the_safety_distance() {
    let (_, _, m) = run_fault("sensor-noise.toml");
    assert_outputs_sane(&m);
    assert_eq!(m.violations, 0);
    assert!(m.min_h >= -1e-6, "h reached {:e}", m.min_h);
    // Noisy readings are never mistaken for a frozen sensor.
    assert!(!m.fault_ticks.contains_key("stale_force"));
}

#[test]
fn a_frozen_force_sensor_is_reported_and_replaced_by_the_observer() {
    let (_, r, m) = run_fault("force-dropout.toml");
    assert_outputs_sane(&m);
    assert_eq!(m.violations, 0);
    assert!(m.min_h >= -1e-6, "h reached {:e}", m.min_h);
    let stale = m.fault_ticks.get("stale_force").copied().unwrap_or(0);
    // Frozen over [2.0, 3.5) s, flagged from 20 ms in: 1480 periods.
    assert!((1470..=1490).contains(&stale), "stale for {stale} periods");
    let first = r.samples.iter().find(|x| x.faults.bits() & 4 != 0).unwrap();
    assert!((first.t - 2.02).abs() < 2e-3, "flagged at {}", first.t);
}

#[test]
fn an_obstacle_jumping_inside_the_safety_distance_is_left_and_not_reentered() {
    let (s, r, m) = run_fault("obstacle-jump.toml");
    assert_outputs_sane(&m);
    let jump = s.obstacles[0].jump.as_ref().unwrap().time;
    let inside: Vec<_> = r.samples.iter().filter(|x| x.h < 0.0).collect();
    assert!(!inside.is_empty(), "the jump put the flange inside");
    assert!(inside.iter().all(|x| x.t >= jump));
    assert_eq!(
        m.fault_ticks.get("inside_safety").copied(),
        Some(inside.len())
    );
    // Out within a second of the jump, along the barrier's decay, and out for good.
    let exit = r
        .samples
        .iter()
        .find(|x| x.t > jump && x.h >= 0.0)
        .expect("leaves the sphere");
    assert!(exit.t - jump < 1.0, "left after {} s", exit.t - jump);
    let after = r.samples.iter().filter(|x| x.t > exit.t);
    for x in after {
        assert!(x.h >= -1e-6, "re-entered at t = {}: h = {:e}", x.t, x.h);
    }
}

#[test]
fn a_stretched_arm_is_flagged_clipped_and_never_nan() {
    let (_, _, m) = run_fault("singularity.toml");
    assert_outputs_sane(&m);
    // near the singularity the model is damped, not dropped
    assert!(m.fault_ticks.get("damped_model").copied().unwrap_or(0) > 100);
    assert_eq!(m.fault_ticks.get("model"), None, "{:?}", m.fault_ticks);
    // the rate limit, the damped model and the model-error estimate keep the
    // command from the effort limit here: the paper's controller, with no
    // rate limit, no model-error estimate, no joint guard and a
    // stiffer spring (600 N/m) pulling beyond reach, reaches it
    let path = format!(
        "{}/scenarios/faults/singularity.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut s = Scenario::load(&path).unwrap();
    s.torque_rate_limit = 0.0;
    s.model_error_time_constant = 0.0;
    s.velocity_guard.0 = 0.0;
    s.position_guard.0 = 0.0;
    s.stiffness = 600.0;
    s.damping = 2.0 * s.stiffness.sqrt();
    let m = metrics(&s, &run(&s).unwrap());
    assert_outputs_sane(&m);
    // the reference beyond reach asks for more than the drives give: clipped, and said so
    let clipped = m.fault_ticks.get("torque_clipped").copied().unwrap_or(0);
    assert!(clipped >= 1, "no tick clipped: {:?}", m.fault_ticks);
    assert!(
        m.effort_ratio_max > 0.999,
        "the clip bound: {}",
        m.effort_ratio_max
    );
    assert_eq!(m.violations, 0);
    assert!(m.min_h >= -1e-6, "h reached {:e}", m.min_h);
}

#[test]
fn an_infeasible_hard_qp_is_answered_by_the_soft_one() {
    // Gamma = 0: the inputs move nothing, x_j = Phi^j x_0, and a row that x_1
    // violates makes the hard problem infeasible.
    let mut qp = PandaPviSafeQp::default();
    let (n, nx, _, _) = qp.dims();
    for i in 0..nx {
        qp.set_phi(i, i, 1.0);
        qp.set_x0(i, 0.1);
    }
    qp.set_row(0, 0, 1.0);
    for j in 1..=n {
        qp.set_rhs(j, 0, 0.05);
    }
    let (status, _) = qp.solve();
    assert_eq!(status, QpStatus::SoftSolved);
    for j in 1..=n {
        assert!((qp.state(j, 0) - 0.1).abs() < 1e-8);
    }
    let soft = qp.soft_solution();
    for j in 0..n {
        assert!(
            (soft.slack[j][0] - 0.05).abs() < 1e-6,
            "slack {}",
            soft.slack[j][0]
        );
    }
    // A feasible instance is solved by the hard QP alone.
    for j in 1..=n {
        qp.set_rhs(j, 0, 0.2);
    }
    assert_eq!(qp.solve().0, QpStatus::Solved);
}

#[test]
fn the_momentum_observer_recovers_a_constant_flange_force() {
    let model = Panda::locked();
    let q0 = SVector::<f64, 6>::from([0.0, -0.6, 0.0, -2.3, 0.0, 1.7]);
    let mut plant = Plant::new(Panda::locked(), q0);
    let force = Vector3::new(5.0, -3.0, 8.0);
    let wrench = Vector6::new(force.x, force.y, force.z, 0.0, 0.0, 0.0);
    let mut observer = MomentumObserver::new(50.0);
    let dt = 1e-3;
    let mut tau = SVector::<f64, 6>::zeros();
    for k in 0..300 {
        let s = model.evaluate(&plant.q, &plant.qd);
        observer.update(&s, &plant.qd, &tau, if k == 0 { 0.0 } else { dt });
        // gravity compensation and joint damping, so the arm drifts slowly
        tau = s.gravity - plant.qd * 5.0;
        plant.step(&tau, &wrench, dt);
    }
    let s = model.evaluate(&plant.q, &plant.qd);
    observer.update(&s, &plant.qd, &tau, dt);
    let estimate = observer.flange_force(&s).expect("regular pose");
    // Within 2 %: the 20 ms lag of K_O = 50 /s while J changes, and the
    // rectangle rule against the plant's RK4 (measured: 0.09 N of 9.9 N).
    assert!(
        (estimate - force).norm() < 0.02 * force.norm(),
        "estimate {estimate:?} against {force:?}"
    );
}

#[test]
fn a_non_finite_joint_state_holds_the_last_command() {
    // found by the Python package's tests: with q NaN, gravity is NaN too,
    // and the command was NaN; now the last command is held, flagged
    let s = Scenario::load("free-gamma-5").unwrap();
    let (mut c, q0) = pvi::sim::run::panda_controller::<PandaPviSafeQp>(&s, true).expect("builds");
    let first = c.step(0.0, &q0, &SVector::zeros(), &Vector3::zeros());
    let nan = SVector::<f64, 6>::repeat(f64::NAN);
    let tick = c.step(0.001, &nan, &SVector::zeros(), &Vector3::zeros());
    assert!(tick.tau.iter().all(|v| v.is_finite()), "{:?}", tick.tau);
    assert_eq!(tick.tau, first.tau);
    assert!(tick
        .record
        .faults
        .contains(pvi::controller::Faults::NON_FINITE_INPUT));
    // and the controller comes back with the state
    let back = c.step(0.002, &q0, &SVector::zeros(), &Vector3::zeros());
    assert!(back.tau.iter().all(|v| v.is_finite()));
}

/// At rest exactly at the orientation it holds (sticking friction keeps it
/// there) the arm still gets finite torques, and moves out of a sphere's way
/// (campaign 2026, run 2052: the orientation error was NaN on every tick).
#[test]
fn an_arm_at_rest_at_its_held_orientation_keeps_commanding_and_gives_way() {
    let (_, r, m) = run_fault("held-orientation.toml");
    assert_outputs_sane(&m);
    let held = r
        .samples
        .iter()
        .filter(|x| x.faults.contains(pvi::controller::Faults::NON_FINITE_INPUT))
        .count();
    assert_eq!(held, 0, "ticks held for a non-finite value");
    assert_eq!(m.violations, 0);
    assert!(m.min_h >= 0.0, "h reached {:e}", m.min_h);
}
