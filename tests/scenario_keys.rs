//! The scenario keys of the paper-comparison leads (docs/paper-comparison.md)
//! refuse a bad value by name in one line, and a good value reaches the
//! scenario.

use pvi::barrier::Linearisation;
use pvi::prediction::Predictor;
use pvi::sim::scenario::BUILT_IN;
use pvi::sim::Scenario;

fn text_of(id: &str) -> &'static str {
    BUILT_IN
        .iter()
        .find(|(name, _)| *name == id)
        .expect("built in")
        .1
}

/// free-gamma-5 with `line` added after `robot = "panda"`.
fn with(line: &str) -> Result<Scenario, String> {
    let text =
        text_of("free-gamma-5").replace("robot = \"panda\"", &format!("robot = \"panda\"\n{line}"));
    Scenario::parse(&text, "s.toml").map_err(|e| e.to_string())
}

#[test]
fn bad_values_are_refused_by_key_in_one_line() {
    let cases = [
        ("velocity_filter = -0.01", "velocity_filter:"),
        ("velocity_filter = 5.0", "velocity_filter:"),
        (
            "model_error_time_constant = -0.01",
            "model_error_time_constant:",
        ),
        (
            "model_error_time_constant = nan",
            "model_error_time_constant:",
        ),
        (
            "velocity_guard_time_constant = -0.01",
            "velocity_guard_time_constant:",
        ),
        ("velocity_guard_onset = 0", "velocity_guard_onset:"),
        ("velocity_guard_onset = 1.5", "velocity_guard_onset:"),
        ("velocity_guard_onset = nan", "velocity_guard_onset:"),
        ("position_guard_zone = -0.1", "position_guard_zone:"),
        ("position_guard_zone = 2.0", "position_guard_zone:"),
        ("position_guard_frequency = 0", "position_guard_frequency:"),
        (
            "position_guard_frequency = inf",
            "position_guard_frequency:",
        ),
        ("linearisation = \"sideways\"", "linearisation:"),
        ("barrier_velocity_term = 1", "barrier_velocity_term"),
        ("horizon = 7", "horizon:"),
        ("horizon = 20\ntorque_rate_limit = 0.0", "horizon:"),
        ("modification = \"torque\"", "modification:"),
        // the gains baseline is a 1-step controller
        ("modification = \"gains\"", "modification:"),
    ];
    for (line, key) in cases {
        let e = with(line).expect_err(line);
        assert!(e.starts_with("s.toml") && e.contains(key), "{line}: {e}");
        assert!(!e.contains('\n'), "{line}: {e}");
    }
    let predictor =
        text_of("free-gamma-5").replace("predictor = \"linear\"", "predictor = \"quadratic\"");
    let e = Scenario::parse(&predictor, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("predictor:") && e.contains("linear_reading"),
        "{e}"
    );
    // the 1-step baseline has no solvers at other horizons
    let one_step = text_of("free-one-step-gamma-5")
        .replace("robot = \"panda\"", "robot = \"panda\"\nhorizon = 20");
    let e = Scenario::parse(&one_step, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("horizon:"), "{e}");
}

#[test]
fn good_values_reach_the_scenario() {
    let s = with(
        "velocity_filter = 0.005\nlinearisation = \"base_ray\"\nbarrier_velocity_term = false\nmodel_error_time_constant = 0",
    )
    .unwrap();
    assert_eq!(s.velocity_filter, 0.005);
    let guard = with("velocity_guard_time_constant = 0.05\nvelocity_guard_onset = 0.7").unwrap();
    assert_eq!(guard.velocity_guard, (0.05, 0.7));
    let guard = with("position_guard_zone = 0\nposition_guard_frequency = 35").unwrap();
    assert_eq!(guard.position_guard, (0.0, 35.0));
    assert_eq!(s.model_error_time_constant, 0.0);
    assert_eq!(s.barrier.linearisation, Linearisation::BaseRay);
    assert!(!s.barrier.velocity_term);
    let d = with("").unwrap();
    assert_eq!(d.velocity_filter, 0.0);
    assert_eq!(
        d.velocity_guard,
        (
            pvi::joint_guard::VELOCITY_GUARD_TIME_CONSTANT,
            pvi::joint_guard::VELOCITY_GUARD_ONSET
        )
    );
    assert_eq!(
        d.position_guard,
        (
            pvi::joint_guard::POSITION_GUARD_ZONE,
            pvi::joint_guard::POSITION_GUARD_FREQUENCY
        )
    );
    assert_eq!(
        d.model_error_time_constant,
        pvi::controller::model_error::TIME_CONSTANT
    );
    assert_eq!(d.barrier.linearisation, Linearisation::Nearest);
    assert!(d.barrier.velocity_term);
    for n in [5, 10, 20, 40] {
        with(&format!("horizon = {n}")).unwrap_or_else(|e| panic!("horizon {n}: {e}"));
    }
    let reading =
        text_of("force-pred").replace("predictor = \"linear\"", "predictor = \"linear_reading\"");
    let s = Scenario::parse(&reading, "s.toml").unwrap();
    assert_eq!(s.predictor, Predictor::LinearFromReading);
    assert!(
        Scenario::load("free-one-step-gains-gamma-5")
            .unwrap()
            .gain_variation
    );
    assert!(
        !Scenario::load("free-one-step-gamma-5")
            .unwrap()
            .gain_variation
    );
}
