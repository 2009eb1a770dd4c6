//! The paper's scenarios in closed loop: safety in every one, and the shapes
//! the paper reports where this simulation reproduces them.

use pvi::sim::report::metrics;
use pvi::sim::scenario::BUILT_IN;
use pvi::sim::{run, run_timed, Pace, Scenario};

fn run_metrics(id: &str) -> pvi::sim::metrics::Metrics {
    run_with(id, "")
}

#[test]
fn every_scenario_keeps_the_safety_distance() {
    for (id, _) in BUILT_IN {
        let s = Scenario::load(id).expect("built-in scenario");
        let r = run(&s).expect("runs");
        let m = metrics(&s, &r);
        println!(
            "{id}: d_min {:.4}, min_h {:.3e}, violations {}, non_solved {}, final_error {:.4}",
            m.d_min, m.min_h, m.violations, m.non_solved, m.final_error
        );
        let radius = s
            .obstacles
            .iter()
            .map(|o| o.radius)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(m.violations, 0, "{id}: closer than D_s - 1 mm");
        assert!(m.d_min >= radius - 1e-3, "{id}: d_min {}", m.d_min);
        assert!(m.min_h >= -1e-6, "{id}: h reached {:e}", m.min_h);
        // measured: 0.5-2.5 mm on the Panda, 6.3 mm on di2d
        assert!(m.final_error < 0.01, "{id}: final error {}", m.final_error);
        // the torque rate is measured on the Panda (none on the double integrator)
        let per_joint = m.tau_rate_max_per_joint.iter().copied().fold(0.0, f64::max);
        assert_eq!(m.tau_rate_max, per_joint, "{id}");
        assert_eq!(
            m.tau_rate_max > 0.0,
            id != "di2d",
            "{id}: {}",
            m.tau_rate_max
        );
        assert!(m.tau_rate_max.is_finite(), "{id}");
        // libfranka stops the robot beyond a joint's velocity limit
        let fastest = m.joint_velocity_ratio_max;
        assert_eq!(fastest, fastest_joint(&r), "{id}");
        assert!(fastest <= 1.0, "{id}: a joint at {fastest} of its limit");
        assert_eq!(
            m.joint_position_excess_max, 0.0,
            "{id}: outside a joint's range"
        );
    }
}

/// The largest ratio of a plant joint's velocity to its limit over a run.
fn fastest_joint(r: &pvi::sim::RunResult) -> f64 {
    r.samples
        .iter()
        .map(|x| x.joint_velocity_ratio)
        .fold(0.0, f64::max)
}

/// The metrics of built-in scenario `id` with the scenario lines `extra` added.
fn run_with(id: &str, extra: &str) -> pvi::sim::metrics::Metrics {
    let text = BUILT_IN.iter().find(|(name, _)| *name == id).unwrap().1;
    let text = text.replace("robot = \"panda\"", &format!("robot = \"panda\"\n{extra}"));
    let s = Scenario::parse(&text, "s.toml").unwrap();
    metrics(&s, &run(&s).expect("runs"))
}

#[test]
fn the_position_guard_keeps_joint_3_within_its_range_on_the_guidance_path() {
    // holding the flange's orientation over guidance-pvi's path winds joint 3
    let deepest = |extra| run_with("guidance-pvi", extra).joint_position_excess_max;
    let (with, without) = (deepest(""), deepest("position_guard_zone = 0"));
    println!("joint beyond its range by {with:.3} rad guarded, {without:.3} without");
    // docs/campaign.md, item 11, gives both figures
    assert!(
        without > 0.05,
        "the path no longer needs the guard: {without}"
    );
    assert_eq!(with, 0.0);
}

#[test]
fn the_velocity_guard_keeps_joints_1_and_3_within_their_limits_near_q2_0() {
    // force-pred passes q2 = -0.2, where the axes of joints 1 and 3 line up
    let fastest = |extra| run_with("force-pred", extra).joint_velocity_ratio_max;
    let (with, without) = (fastest(""), fastest("velocity_guard_time_constant = 0"));
    println!("fastest joint over its limit: {with:.3} guarded, {without:.3} without");
    // docs/campaign.md, item 10, gives both figures
    assert!(
        without > 1.0,
        "the scenario no longer needs the guard: {without}"
    );
    assert!(with < 0.8, "{with}");
}

#[test]
fn the_logged_torque_rate_is_the_largest_rate_and_the_applied_torque_the_commanded() {
    let s = Scenario::load("force-pred").unwrap();
    let r = run(&s).unwrap();
    let m = metrics(&s, &r);
    let largest = r
        .samples
        .iter()
        .flat_map(|x| x.tau_rate)
        .fold(0.0f64, f64::max);
    assert_eq!(largest, m.tau_rate_max);
    // the controller keeps the rate, so the interface passes every command
    assert_eq!(m.rate_limited_ticks, 0);
    for x in &r.samples {
        assert!(!x.rate_limited);
        for i in 0..6 {
            assert!((x.tau_applied[i] - x.tau[i]).abs() <= 1e-12, "t = {}", x.t);
        }
    }
    println!("force-pred: tau_rate_max {largest:.0} N m/s");
}

#[test]
fn free_gamma_shape_d_min_and_t_dur_fall_as_gamma_grows() {
    let m: Vec<_> = ["free-gamma-1", "free-gamma-3", "free-gamma-5"]
        .iter()
        .map(|id| run_metrics(id))
        .collect();
    for w in m.windows(2) {
        assert!(
            w[1].d_min < w[0].d_min,
            "d_min: {} then {}",
            w[0].d_min,
            w[1].d_min
        );
        assert!(
            w[1].t_dur < w[0].t_dur,
            "t_dur: {} then {}",
            w[0].t_dur,
            w[1].t_dur
        );
    }
}

#[test]
fn double_integrator_detours_and_rejoins() {
    let s = Scenario::load("di2d").unwrap();
    let r = run(&s).unwrap();
    let m = metrics(&s, &r);
    let off: f64 = r
        .samples
        .iter()
        .map(|x| {
            ((x.position[0] - x.reference[0]).powi(2) + (x.position[1] - x.reference[1]).powi(2))
                .sqrt()
        })
        .fold(0.0, f64::max);
    assert!(off > 0.2, "the path leaves the reference by {off} m");
    assert!(m.d_min >= 0.5 - 1e-3);
    // rejoined: in the last second the tracking error is the nominal lag only
    let tail = &r.samples[r.samples.len() - 10..];
    for x in tail {
        let d = ((x.position[0] - x.nominal[0]).powi(2) + (x.position[1] - x.nominal[1]).powi(2))
            .sqrt();
        assert!(
            d < 0.05,
            "not rejoined: {d} m from the nominal path at t = {}",
            x.t
        );
    }
}

#[test]
fn timing_runs_repeat_the_motion_and_keep_the_smallest_times() {
    // The Panda (model, plant, solver) up to just past its first active rows (t = 1.89 s).
    let mut s = Scenario::load("free-gamma-5").unwrap();
    s.duration = 2.0;
    let once = run(&s).unwrap();
    let thrice = run_timed(&s, 3, Pace::Free).expect("the repeats reproduce the first run");
    assert_eq!((once.timing_runs, thrice.timing_runs), (1, 3));
    assert_eq!(once.samples.len(), thrice.samples.len());
    for (a, b) in once.samples.iter().zip(&thrice.samples) {
        // the same motion as a single run, bit for bit
        assert_eq!(a.position, b.position, "t = {}", a.t);
        assert_eq!(a.nominal, b.nominal, "t = {}", a.t);
        assert_eq!(a.tick_us_best, a.tick_us);
        assert!(b.tick_us_best > 0.0 && b.solve_us_best > 0.0);
    }
    assert!(
        thrice.samples.iter().any(|x| x.iterations > 0),
        "a row was active"
    );
    let m = metrics(&s, &thrice);
    assert_eq!(m.timing_runs, 3);
}

#[test]
fn a_paced_run_takes_its_duration_and_moves_as_a_free_one() {
    let mut s = Scenario::load("free-gamma-5").unwrap();
    s.duration = 0.3;
    let free = run(&s).unwrap();
    for pace in [Pace::Sleep, Pace::Spin] {
        let start = std::time::Instant::now();
        let paced = run_timed(&s, 1, pace).unwrap();
        let wall = start.elapsed().as_secs_f64();
        // the last of 300 ticks is due 299 periods after the first
        assert!(wall >= 0.299, "{pace:?}: 0.3 s simulated in {wall} s");
        assert_eq!(paced.pace, pace);
        for (a, b) in free.samples.iter().zip(&paced.samples) {
            assert_eq!(a.position, b.position, "{pace:?}, t = {}", a.t);
        }
    }
}

#[test]
fn force_pred_linear_beats_constant_beats_zero_except_the_last_steps() {
    // Fig. 9 of the paper: force-prediction MAE per horizon step.
    let s = Scenario::load("force-pred").unwrap();
    let r = run(&s).unwrap();
    let e = pvi::cli::simulate::prediction_errors(&s, &r, 10);
    let mae = |kind: &str| -> Vec<f64> {
        e["prediction_mae_per_step"][kind]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (zero, constant, linear) = (mae("zero"), mae("constant"), mae("linear"));
    println!("zero {zero:.2?}\nconstant {constant:.2?}\nlinear {linear:.2?}");
    for j in 0..8 {
        assert!(
            linear[j] < constant[j] && constant[j] < zero[j],
            "step {}: linear {} constant {} zero {}",
            j + 1,
            linear[j],
            constant[j],
            zero[j]
        );
    }
}

#[test]
fn guidance_ramps_over_the_papers_ten_seconds() {
    // section VI-E: "linearly during 10 s until reaching rho_F"
    for id in ["guidance-pvi", "guidance-one-step"] {
        let s = Scenario::load(id).unwrap();
        let w = &s.reference.waypoints;
        assert_eq!((w.len(), w[0][0], w[1][0]), (2, 0.0, 10.0), "{id}: {w:?}");
        assert!(s.duration >= 10.0, "{id}: {}", s.duration);
    }
}

#[test]
fn the_gain_varying_baseline_stops_at_the_sphere_and_pvi_does_not() {
    // Fig. 7: the 1-step robot "kept a velocity close to zero in all its
    // components until after t = 6 s"; PVI moved off before t = 4 s
    let gains = run_metrics("free-one-step-gains-gamma-5");
    let pvi = run_metrics("free-gamma-5");
    println!(
        "gains: stall {:.2} s, mae {:.4} m, deviation {:.2} s; pvi: stall {:.2} s, mae {:.4} m, deviation {:.2} s",
        gains.stall_s, gains.mae_position, gains.deviation_s, pvi.stall_s, pvi.mae_position, pvi.deviation_s
    );
    assert!(gains.stall_s > 2.0, "gains stall {}", gains.stall_s);
    assert_eq!(pvi.stall_s, 0.0);
    assert!(gains.mae_position > 3.0 * pvi.mae_position);
    assert!(gains.deviation_s > pvi.deviation_s);
    assert_eq!(gains.violations, 0);
}
