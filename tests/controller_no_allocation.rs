//! The controller's `step` never allocates: a counting global allocator
//! around many control periods of the PVI controller on the Panda, with an
//! obstacle between the flange and the reference so that the constrained
//! path (rows active, the finish, the interior point) runs too.

use nalgebra::{SVector, Vector3};
use pvi::barrier::Obstacle;
use pvi::controller::{CartesianMpc, Faults, Settings, Trajectory};
use pvi::impedance::Gains;
use pvi::panda::Panda;
use pvi::prediction::Predictor;
use pvi::qp::PandaPviQp;
use pvi::robot::{PandaController, RotationalGains};
mod common;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

#[test]
fn controller_step_does_not_allocate() {
    let settings = Settings {
        gains: Gains::critically_damped(150.0),
        gamma: 5.0,
        prediction_step: 0.1,
        predictor: Predictor::Linear,
        f_mod_limit: 100.0,
        planning_margin: 0.002,
        stale_force_ticks: 20,
        absolute_damping: false,
        acceleration_metric: false,
        f_mod_rate_limit: 0.0,
        barrier: Default::default(),
        gain_variation: false,
        warm_start: true,
        model_error_time_constant: 0.05,
    };
    let reference = Trajectory::line(
        Vector3::new(0.358, -0.2, 0.395),
        Vector3::new(0.458, 0.3, 0.495),
        0.0,
        10.0,
    );
    let model = Panda::locked();
    let q = SVector::<f64, 6>::from([0.0, -0.6, 0.0, -2.3, 0.0, 1.7]);
    // 1 cm outside D_s = 5 cm, on the way from the flange to the reference
    let flange = model.flange_pose(&q).0;
    let towards = (reference.at(0.0).0 - flange).normalize();
    let obstacle = Obstacle::fixed(flange + towards * 0.06, 0.05);
    let mpc = CartesianMpc::<PandaPviQp, 3, 6, 9>::new(
        PandaPviQp::new(),
        settings,
        reference,
        &[obstacle],
    )
    .unwrap();
    let orientation = model.flange_pose(&q).1;
    let mut controller = PandaController::new(
        model,
        mpc,
        RotationalGains {
            stiffness: 10.0,
            damping: 6.0,
        },
        orientation,
    );
    let qd = SVector::<f64, 6>::from([0.05, -0.02, 0.0, 0.03, 0.0, 0.01]);
    controller.step(0.0, &q, &qd, &Vector3::zeros());
    let before = common::allocations();
    let (mut solved, mut constrained, mut guarded) = (0, 0, 0);
    // joint 1 beyond its velocity guard's onset on every tenth tick
    let fast = SVector::<f64, 6>::from([1.5, -0.02, 0.0, 0.03, 0.0, 0.01]);
    for k in 1..500 {
        let t = k as f64 * 1e-3;
        let qd = if k % 10 == 0 { &fast } else { &qd };
        let tick = controller.step(t, &q, qd, &Vector3::new(0.0, 0.0, -5.0 * t));
        guarded += usize::from(tick.record.faults.contains(Faults::VELOCITY_GUARD));
        if !tick.record.fallback {
            solved += 1;
            constrained += usize::from(tick.record.iterations > 0);
        }
        assert!(tick.tau.iter().all(|v| v.is_finite()));
    }
    let after = common::allocations();
    assert_eq!(after - before, 0, "step allocated {} times", after - before);
    assert!(solved > 400, "{solved} solved");
    assert_eq!(guarded, 49, "the velocity guard acted on {guarded} ticks");
    println!("{solved} solved, {constrained} on the constrained path");
    assert!(
        constrained > 100,
        "only {constrained} ticks took the constrained path"
    );
}
