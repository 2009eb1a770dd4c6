//! Sweeps: one scenario over a grid of values of any of its keys
//! (`gamma`, `horizon`, `prediction_step`, `stiffness`,
//! `obstacles.0.centre.0`, `push.amplitude`, ...), every point simulated
//! with its nominal twin, in parallel on all cores, and the metrics of each
//! point in a CSV and a plot ([`plot`]). The paper's Table I is the sweep
//! `gamma=1,3,5` of free-gamma-5.
//!
//! An axis is `KEY=VALUES` (the values replace the key's) or `KEY+=VALUES`
//! (they are added to the scenario's own number: an offset). VALUES is a
//! comma-separated list (`1,3,5`, `pvi,one_step`) or `START:STOP:COUNT`,
//! COUNT evenly spaced numbers from START to STOP. A KEY is a dotted path
//! into the scenario's TOML; a number in it indexes an array.

pub mod plot;

use crate::sim::metrics::Metrics;
use crate::sim::{report, run, Scenario};
use std::fmt::Write as _;
use std::path::Path;
use std::str::FromStr;

/// Most points of one sweep (the product of its axes' lengths).
pub const MAX_POINTS: usize = 10_000;

/// One axis of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The dotted key path.
    pub key: String,
    /// Its values, in order.
    pub values: Vec<toml::Value>,
    /// The values are added to the scenario's own number.
    pub offset: bool,
}

impl FromStr for Axis {
    type Err = String;
    fn from_str(text: &str) -> Result<Axis, String> {
        let (key, values, offset) = match text.split_once("+=") {
            Some((k, v)) => (k, v, true),
            None => match text.split_once('=') {
                Some((k, v)) => (k, v, false),
                None => {
                    return Err(format!(
                        "expected KEY=VALUES or KEY+=VALUES, found \"{text}\""
                    ))
                }
            },
        };
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(format!(
                "\"{key}\" is not a key path (e.g. gamma, obstacles.0.centre.1)"
            ));
        }
        let values = values_of(values.trim())?;
        if offset && values.iter().any(|v| v.as_float().is_none()) {
            return Err(format!("{key}+=: an offset takes numbers"));
        }
        Ok(Axis {
            key: key.to_owned(),
            values,
            offset,
        })
    }
}

/// `START:STOP:COUNT` or a comma-separated list.
fn values_of(text: &str) -> Result<Vec<toml::Value>, String> {
    if text.is_empty() {
        return Err("no values".into());
    }
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() == 3 {
        let bad = || format!("\"{text}\": expected START:STOP:COUNT with numbers and COUNT >= 2");
        let start: f64 = parts[0].trim().parse().map_err(|_| bad())?;
        let stop: f64 = parts[1].trim().parse().map_err(|_| bad())?;
        let count: usize = parts[2].trim().parse().map_err(|_| bad())?;
        if !(2..=MAX_POINTS).contains(&count) || !start.is_finite() || !stop.is_finite() {
            return Err(bad());
        }
        let step = (stop - start) / (count - 1) as f64;
        return Ok((0..count)
            .map(|i| toml::Value::Float(start + step * i as f64))
            .collect());
    }
    text.split(',').map(|v| value_of(v.trim())).collect()
}

/// A number (every number is a float, so that a float key accepts `1`), a
/// boolean, or else a string.
fn value_of(text: &str) -> Result<toml::Value, String> {
    if text.is_empty() {
        return Err("an empty value in the list".into());
    }
    if let Ok(v) = text.parse::<f64>() {
        return if v.is_finite() {
            Ok(toml::Value::Float(v))
        } else {
            Err(format!("\"{text}\" is not a finite number"))
        };
    }
    Ok(match text {
        "true" => toml::Value::Boolean(true),
        "false" => toml::Value::Boolean(false),
        _ => toml::Value::String(text.to_owned()),
    })
}

/// One point of the grid: its value on each axis and its scenario.
#[derive(Clone, Debug)]
pub struct Point {
    /// The value set on each axis (after the offset), as written to the CSV.
    pub values: Vec<String>,
    /// The scenario at this point.
    pub scenario: Scenario,
}

/// The scenario's TOML with `value` at `path` (added to the number there
/// with `offset`). Integer keys (`horizon`, `seed`) take whole numbers.
fn set(
    root: &mut toml::Value,
    path: &str,
    value: &toml::Value,
    offset: bool,
) -> Result<toml::Value, String> {
    let mut node = root;
    let parts: Vec<&str> = path.split('.').collect();
    for (depth, part) in parts.iter().enumerate() {
        let last = depth + 1 == parts.len();
        let here = parts[..=depth].join(".");
        node = match node {
            toml::Value::Table(t) if last && !offset => {
                let stored = match (t.get(*part), value) {
                    (None | Some(toml::Value::Integer(_)), toml::Value::Float(f))
                        if f.fract() == 0.0 && integer_key(part) =>
                    {
                        toml::Value::Integer(*f as i64)
                    }
                    _ => value.clone(),
                };
                t.insert((*part).to_owned(), stored.clone());
                return Ok(stored);
            }
            toml::Value::Table(t) => t
                .get_mut(*part)
                .ok_or_else(|| format!("{here}: the scenario has no such key"))?,
            toml::Value::Array(a) => {
                let i: usize = part
                    .parse()
                    .map_err(|_| format!("{here}: an array needs an index"))?;
                let len = a.len();
                a.get_mut(i)
                    .ok_or_else(|| format!("{here}: index {i} beyond the array's {len}"))?
            }
            _ => return Err(format!("{here}: not a table or an array")),
        };
    }
    let base = match node {
        toml::Value::Float(f) => *f,
        toml::Value::Integer(i) => *i as f64,
        _ => return Err(format!("{path}: an offset needs a number there")),
    };
    if !offset {
        *node = value.clone();
        return Ok(value.clone());
    }
    let sum = toml::Value::Float(base + value.as_float().unwrap_or(0.0));
    *node = sum.clone();
    Ok(sum)
}

/// Keys the scenario file reads as whole numbers.
fn integer_key(key: &str) -> bool {
    matches!(key, "horizon" | "seed" | "stale_force_ticks")
}

/// A value as the CSV and the plot write it.
pub(crate) fn label(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{}", (f * 1e12).round() / 1e12),
        other => other.to_string(),
    }
}

/// Every point of the grid over `axes` of the scenario `text` (the first
/// axis varies slowest), each checked as a scenario; `origin` names it.
pub fn grid(text: &str, origin: &str, axes: &[Axis]) -> Result<Vec<Point>, String> {
    let base: toml::Value = toml::from_str(text).map_err(|e| format!("{origin}: {e}"))?;
    let count = axes.iter().map(|a| a.values.len()).product::<usize>();
    if axes.is_empty() || count > MAX_POINTS {
        return Err(format!(
            "a sweep needs 1 to {MAX_POINTS} points, {count} asked for"
        ));
    }
    let mut points = Vec::with_capacity(count);
    for n in 0..count {
        let mut doc = base.clone();
        let mut values = Vec::with_capacity(axes.len());
        let mut rest = n;
        let mut picks = vec![0; axes.len()];
        for (i, axis) in axes.iter().enumerate().rev() {
            picks[i] = rest % axis.values.len();
            rest /= axis.values.len();
        }
        for (axis, &pick) in axes.iter().zip(&picks) {
            let set_to = set(&mut doc, &axis.key, &axis.values[pick], axis.offset)?;
            values.push(label(&set_to));
        }
        let name = format!("{origin} at {}", describe(axes, &values));
        let text = toml::to_string(&doc).map_err(|e| format!("{name}: {e}"))?;
        let scenario = Scenario::parse(&text, &name).map_err(|e| e.to_string())?;
        points.push(Point { values, scenario });
    }
    Ok(points)
}

fn describe(axes: &[Axis], values: &[String]) -> String {
    let pairs: Vec<String> = axes
        .iter()
        .zip(values)
        .map(|(a, v)| format!("{} = {v}", a.key))
        .collect();
    pairs.join(", ")
}

/// A point's metrics, or why it could not run.
pub type Outcome = Result<Metrics, String>;

/// Simulates every point (with its nominal twin) on `threads` threads.
pub fn run_points(
    points: &[Point],
    threads: Option<usize>,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Outcome>, String> {
    crate::parallel::map(points, threads, done, |p| {
        run(&p.scenario)
            .map(|r| report::metrics(&p.scenario, &r))
            .map_err(|e| e.to_string())
    })
}

/// One number of a run's metrics.
pub type MetricOf = fn(&Metrics) -> f64;

/// The metrics in sweep.csv, after the axes' columns: (column, value of a run).
pub const COLUMNS: [(&str, MetricOf); 18] = [
    ("d_min_m", |m| m.d_min),
    ("t_dur_s", |m| m.t_dur),
    ("mae_position_m", |m| m.mae_position),
    ("mae_position_window_m", |m| m.mae_position_window),
    ("mae_position_window_axis_sum_m", |m| {
        m.mae_position_window_axis_sum
    }),
    ("deviation_s", |m| m.deviation_s),
    ("deviation_start_s", |m| {
        m.deviation_start_s.unwrap_or(f64::NAN)
    }),
    ("stall_s", |m| m.stall_s),
    ("final_error_m", |m| m.final_error),
    ("violations", |m| m.violations as f64),
    ("clearance_min_m", |m| m.clearance_min.unwrap_or(f64::NAN)),
    ("min_h", |m| m.min_h),
    ("non_solved", |m| m.non_solved as f64),
    ("max_iterations_ticks", |m| m.max_iterations_ticks as f64),
    ("solve_us_median", |m| m.solve_us.median),
    ("solve_us_p99", |m| m.solve_us.p99),
    ("tick_us_p99", |m| m.tick_us.p99),
    ("constrained_solve_us_best_median", |m| {
        m.constrained_solve_us_best.median
    }),
];

/// sweep.csv: one line per point, the axes' values then [`COLUMNS`] and
/// `error` (empty when the point ran).
pub fn csv(axes: &[Axis], points: &[Point], outcomes: &[Outcome]) -> String {
    let mut out = String::new();
    for a in axes {
        let _ = write!(out, "{},", a.key);
    }
    for (name, _) in COLUMNS {
        let _ = write!(out, "{name},");
    }
    out.push_str("error\n");
    for (p, o) in points.iter().zip(outcomes) {
        for v in &p.values {
            let _ = write!(out, "{},", csv_field(v));
        }
        match o {
            Ok(m) => {
                for (_, get) in COLUMNS {
                    let v = get(m);
                    if v.is_finite() {
                        let _ = write!(out, "{v},");
                    } else {
                        out.push(',');
                    }
                }
                out.push('\n');
            }
            Err(e) => {
                out.push_str(&",".repeat(COLUMNS.len()));
                let _ = writeln!(out, "{}", csv_field(e));
            }
        }
    }
    out
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// Writes DIR/sweep.csv and DIR/sweep.svg.
pub fn write(
    out: &Path,
    title: &str,
    axes: &[Axis],
    points: &[Point],
    outcomes: &[Outcome],
) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    for (name, text) in [
        ("sweep.csv", csv(axes, points, outcomes)),
        ("sweep.svg", plot::svg(title, axes, points, outcomes)),
    ] {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_lists_ranges_and_offsets() {
        let a: Axis = "gamma=1,3,5".parse().unwrap();
        assert_eq!(a.values, vec![1.0.into(), 3.0.into(), 5.0.into()]);
        assert!(!a.offset);
        let r: Axis = "obstacles.0.centre.0+=0:0.05:6".parse().unwrap();
        assert!(r.offset);
        assert_eq!(r.values.len(), 6);
        assert!((r.values[5].as_float().unwrap() - 0.05).abs() < 1e-15);
        let c: Axis = "controller=pvi,one_step".parse().unwrap();
        assert_eq!(c.values[1], toml::Value::String("one_step".into()));
        for bad in [
            "gamma",
            "=1",
            "gamma=",
            "gamma=1:2:1",
            "gamma=1:x:3",
            "a..b=1",
            "gamma+=pvi",
            "gamma=1,,2",
        ] {
            assert!(bad.parse::<Axis>().is_err(), "{bad}");
        }
    }

    #[test]
    fn the_grid_sets_each_key_and_checks_each_point() {
        let text = crate::sim::scenario::BUILT_IN[3].1; // free-gamma-5
        let axes: Vec<Axis> = vec![
            "gamma=1,3".parse().unwrap(),
            "obstacles.0.centre.0+=0,0.01".parse().unwrap(),
        ];
        let points = grid(text, "free-gamma-5", &axes).unwrap();
        assert_eq!(points.len(), 4);
        assert_eq!(points[1].values, vec!["1", "0.41"]);
        assert_eq!(points[1].scenario.gamma, 1.0);
        assert!((points[1].scenario.obstacles[0].centre[0] - 0.41).abs() < 1e-12);
        assert_eq!(points[2].scenario.gamma, 3.0);
        let horizon = grid(text, "f", &["horizon=5,20".parse().unwrap()]).unwrap();
        assert_eq!(horizon[1].scenario.horizon, Some(20));
        for (axis, needle) in [
            ("gamma=-1", "gamma: must be a positive number"),
            ("nothing=1", "unknown field `nothing`"),
            ("push.amplitude=1", "push: the scenario has no such key"),
            ("obstacles.3.radius=1", "index 3 beyond"),
            ("horizon=7", "horizon: the generated solvers have"),
        ] {
            let e = grid(text, "f", &[axis.parse().unwrap()]).unwrap_err();
            assert!(e.contains(needle), "{axis}: {e}");
        }
    }
}
