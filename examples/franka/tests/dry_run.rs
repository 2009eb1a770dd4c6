//! The dry run: a log of `pvi simulate` replayed through the torque callback
//! gives back the logged commands, within libfranka's rate, with no stop.

use pvi::qp::PandaPviRateSafeQp;
use pvi::sim::run::panda_controller;
use pvi::sim::{report, run, Scenario};
use pvi_franka::replay::{dry_run, read_log};

#[test]
fn a_simulated_log_replays_to_its_own_commands() {
    let mut s = Scenario::load("free-gamma-5").unwrap();
    // through the first active rows (t = 1.89 s)
    s.duration = 2.5;
    let log = report::csv(&run(&s).unwrap().samples);
    let make = || panda_controller::<PandaPviRateSafeQp>(&s, true).unwrap().0;
    let locked = make().model.locked_angle;
    let recorded = read_log("log.csv", &log, locked).unwrap();
    assert_eq!(recorded.len(), 2500);
    let report = dry_run(&recorded, vec![make(), make()]);
    println!("{report:?}");
    // the log keeps 4 decimals of the torque and 10 digits of the state
    assert!(
        report.largest_difference < 1e-3,
        "{}",
        report.largest_difference
    );
    assert_eq!(report.over_rate, 0);
    assert!(report.rate_max > 0.0 && report.rate_max <= 1000.0);
    assert_eq!(report.stops, 0);
    assert_eq!(report.callback_us.count, 2500);
}

#[test]
fn a_log_without_the_state_columns_is_refused_by_name() {
    let e = read_log("old.csv", "time,x,y,z\n0.0,1,2,3\n", 0.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "old.csv: no column `q1` (a log.csv of `pvi simulate` has it)"
    );
    let bad = "time,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6,fx_meas,fy_meas,fz_meas,tau1,tau2,tau3,tau4,tau5,tau6\n0,1,1,1,1,1,1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,x\n";
    let e = read_log("bad.csv", bad, 0.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "bad.csv: line 2: column `tau6`: `x` is not a number"
    );
}
