//! The checks of a scenario file's values: each refusal names its key, in
//! one line.

use super::{FaultSpec, File, HORIZONS};
use crate::sim::friction::Friction;

/// A key with a range of its own: its name, its value, the test of the
/// range, and the range in words.
type BoundedKey<'a> = (&'a str, Option<f64>, fn(f64) -> bool, &'a str);

/// `value` as one of `options`, else an error that names the key and every option.
pub(super) fn choice<T: Copy>(
    key: &str,
    value: Option<&str>,
    options: &[(&str, T)],
) -> Result<T, String> {
    let value = value.unwrap_or_default();
    if let Some((_, v)) = options.iter().find(|(name, _)| *name == value) {
        return Ok(*v);
    }
    let names: Vec<String> = options.iter().map(|(n, _)| format!("\"{n}\"")).collect();
    let listed = match names.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    };
    Err(format!("{key}: expected {listed}, found \"{value}\""))
}

/// The keys that must be positive numbers.
pub(super) fn check_numbers(f: &File) -> Result<(), String> {
    let positive = [
        ("duration", f.duration),
        ("control_period", f.control_period),
        ("prediction_step", f.prediction_step),
        ("gamma", f.gamma),
        ("stiffness", f.stiffness),
    ];
    for (key, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{key}: must be a positive number, found {v}"));
        }
    }
    let time_constants = [
        ("plant_torque_lag", f.plant_torque_lag),
        ("velocity_filter", f.velocity_filter),
        ("model_error_time_constant", f.model_error_time_constant),
        (
            "velocity_guard_time_constant",
            f.velocity_guard_time_constant,
        ),
    ];
    for (key, v) in time_constants {
        if let Some(v) = v.filter(|v| !(v.is_finite() && (0.0..=1.0).contains(v))) {
            return Err(format!(
                "{key}: must be a time constant in [0, 1] s, found {v}"
            ));
        }
    }
    let bounded: [BoundedKey; 3] = [
        (
            "velocity_guard_onset",
            f.velocity_guard_onset,
            |v| v > 0.0 && v <= 1.0,
            "a fraction of the joints' velocity limits in (0, 1]",
        ),
        (
            "position_guard_zone",
            f.position_guard_zone,
            |v| (0.0..=1.0).contains(&v),
            "a width in [0, 1] rad (0 turns the guard off)",
        ),
        (
            "position_guard_frequency",
            f.position_guard_frequency,
            |v| v > 0.0 && v <= 100.0,
            "a frequency in (0, 100] rad/s",
        ),
    ];
    for (key, v, in_range, range) in bounded {
        if let Some(v) = v.filter(|v| !(v.is_finite() && in_range(*v))) {
            return Err(format!("{key}: must be {range}, found {v}"));
        }
    }
    if let Some(n) = f.horizon {
        if !HORIZONS.contains(&n) {
            return Err(format!(
                "horizon: the generated solvers have N = {HORIZONS:?}, found {n}"
            ));
        }
    }
    if let Some(v) = f.torque_rate_limit {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!(
                "torque_rate_limit: must be a number >= 0 (N m/s; 0 turns it off), found {v}"
            ));
        }
    }
    Ok(())
}

/// The reference, the obstacles and the push, in `dim` coordinates.
pub(super) fn check_geometry(f: &File, dim: usize) -> Result<(), String> {
    if f.reference.waypoints.is_empty()
        || f.reference
            .waypoints
            .iter()
            .any(|w| w.len() != dim + 1 || w.iter().any(|v| !v.is_finite()))
    {
        return Err(format!(
            "reference.waypoints: each row must be [t, {dim} coordinates] of finite numbers"
        ));
    }
    if !(f.reference.period.is_finite() && f.reference.period >= 0.0) {
        return Err(format!(
            "reference.period: must be a number of seconds >= 0, found {}",
            f.reference.period
        ));
    }
    for (i, o) in f.obstacles.iter().enumerate() {
        let bad_velocity = o.velocity.as_ref().is_some_and(|v| v.len() != dim);
        let bad_jump = o
            .jump
            .as_ref()
            .is_some_and(|j| j.centre.len() != dim || !j.time.is_finite());
        let bad_period = !(o.period.is_finite() && o.period >= 0.0);
        if o.centre.len() != dim
            || bad_velocity
            || bad_jump
            || bad_period
            || o.radius.is_nan()
            || o.radius <= 0.0
        {
            return Err(format!(
                "obstacles[{i}]: centre (and velocity, jump.centre) need {dim} numbers, radius > 0 and period >= 0"
            ));
        }
    }
    if let Some(p) = &f.push {
        if p.direction.len() != dim || !["half_sine", "ramp_hold"].contains(&p.profile.as_str()) {
            return Err(format!(
                "push: direction needs {dim} numbers; profile is \"half_sine\" or \"ramp_hold\""
            ));
        }
        let finite = [
            p.amplitude,
            p.start,
            p.duration,
            p.ramp,
            p.release,
            p.period,
        ]
        .iter()
        .chain(&p.direction)
        .all(|v| v.is_finite());
        if !finite || p.duration <= 0.0 || p.ramp < 0.0 || p.release < 0.0 || p.period < 0.0 {
            return Err(format!(
                "push: numbers must be finite, duration > 0, ramp, release and period >= 0 (duration {}, ramp {}, release {}, period {})",
                p.duration, p.ramp, p.release, p.period
            ));
        }
    }
    Ok(())
}

/// `plant_friction`: a boolean (smooth or none) or a model's name.
pub(super) fn plant_friction(value: Option<&toml::Value>) -> Result<Friction, String> {
    match value {
        None | Some(toml::Value::Boolean(false)) => Some(Friction::None),
        Some(toml::Value::Boolean(true)) => Some(Friction::Smooth),
        Some(toml::Value::String(name)) => Friction::parse(name),
        Some(_) => None,
    }
    .ok_or_else(|| {
        let found = value.map(|v| format!("{v:?}"));
        format!(
            "plant_friction: expected true, false, \"none\", \"smooth\" or \"sticking\", found {}",
            found.unwrap_or_default()
        )
    })
}

/// The fault section's noise levels and dropout window.
pub(super) fn check_faults(faults: &FaultSpec) -> Result<(), String> {
    let noise_ok = |v: f64| v.is_finite() && v >= 0.0;
    if !noise_ok(faults.joint_noise) || !noise_ok(faults.joint_velocity_noise) {
        return Err("faults: joint_noise and joint_velocity_noise must be finite and >= 0".into());
    }
    if let Some([a, b]) = faults.force_dropout {
        if !(a.is_finite() && b.is_finite() && a < b) {
            return Err(format!(
                "faults.force_dropout: expected [start, end] with start < end, found [{a}, {b}]"
            ));
        }
    }
    Ok(())
}
