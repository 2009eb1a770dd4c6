//! Writing a run: log.csv, metrics.json and the figures.

use super::error::SimError;
use super::figures::{chart, path, Panel, Series, COLORS};
use super::metrics::{compute, Metrics};
use super::run::{RunResult, Sample};
use super::scenario::{Robot, Scenario};
use std::fmt::Write as _;
use std::path::Path;

const AXES: [&str; 3] = ["x", "y", "z"];

/// Fault names joined by `|` (empty when none).
fn fault_names(f: crate::controller::Faults) -> String {
    crate::controller::Faults::ALL
        .iter()
        .filter(|(flag, _)| f.contains(*flag))
        .map(|(_, name)| *name)
        .collect::<Vec<_>>()
        .join("|")
}

/// The CSV log, one row per control period.
pub fn csv(samples: &[Sample]) -> String {
    let mut out = String::from("time,x,y,z,x_ref,y_ref,z_ref,x_nominal,y_nominal,z_nominal,fx_cmd,fy_cmd,fz_cmd,fx_mod,fy_mod,fz_mod,fx_ext,fy_ext,fz_ext,h,distance,status,iterations,solve_us,tick_us,faults,tau_max,solve_us_best,tick_us_best,tau1,tau2,tau3,tau4,tau5,tau6,applied1,applied2,applied3,applied4,applied5,applied6,rate_limited,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6,fx_meas,fy_meas,fz_meas\n");
    for s in samples {
        let _ = write!(out, "{:.4}", s.t);
        for v in s
            .position
            .iter()
            .chain(&s.reference)
            .chain(&s.nominal)
            .chain(&s.force)
            .chain(&s.f_mod)
            .chain(&s.f_ext)
        {
            let _ = write!(out, ",{v:.6e}");
        }
        let _ = write!(
            out,
            ",{:.6e},{:.6e},{},{},{:.2},{:.2},{},{:.3},{:.2},{:.2}",
            s.h,
            s.distance,
            s.status,
            s.iterations,
            s.solve_us,
            s.tick_us,
            fault_names(s.faults),
            s.tau_max,
            s.solve_us_best,
            s.tick_us_best
        );
        for tau in s.tau.iter().chain(&s.tau_applied) {
            let _ = write!(out, ",{tau:.4}");
        }
        let _ = write!(out, ",{}", u8::from(s.rate_limited));
        for v in s
            .q_measured
            .iter()
            .chain(&s.qd_measured)
            .chain(&s.f_measured)
        {
            let _ = write!(out, ",{v:.9e}");
        }
        out.push('\n');
    }
    out
}

fn series(
    samples: &[Sample],
    label: &str,
    color: &'static str,
    f: impl Fn(&Sample) -> f64,
) -> Series {
    Series::new(label, color, samples.iter().map(|s| (s.t, f(s))).collect())
}

/// The figures of one run: (file name, SVG).
pub fn figures(s: &Scenario, r: &RunResult) -> Vec<(String, String)> {
    let samples = &r.samples;
    let dims = if s.robot == Robot::Panda { 3 } else { 2 };
    let mut out = Vec::new();
    let traj = |label: &str, color, dashed, f: &dyn Fn(&Sample) -> [f64; 3]| {
        (
            label.to_owned(),
            color,
            dashed,
            samples.iter().map(f).collect::<Vec<_>>(),
        )
    };
    let paths = vec![
        traj("controlled", COLORS[0], false, &|x: &Sample| x.position),
        traj("nominal (no barrier)", COLORS[5], true, &|x: &Sample| {
            x.nominal
        }),
        traj("reference", COLORS[2], true, &|x: &Sample| x.reference),
    ];
    let spheres: Vec<([f64; 3], f64)> = s
        .obstacles
        .iter()
        .map(|o| {
            let mut c = [0.0; 3];
            c[..dims].copy_from_slice(&o.centre);
            (c, o.radius)
        })
        .collect();
    let title = format!(
        "{}: path and safety sphere{}",
        s.id,
        if dims == 3 {
            " (Fig. 4, 11)"
        } else {
            " (Fig. 2)"
        }
    );
    out.push(("path.svg".into(), path(&title, &paths, &spheres, dims == 2)));
    out.push((
        "h.svg".into(),
        chart(
            &format!("{}: barrier h over time (Fig. 5)", s.id),
            &[Panel {
                title: "h = |p - p_obs|^2 - D_s^2".into(),
                x_label: "t [s]".into(),
                y_label: "h [m^2]".into(),
                series: vec![series(samples, "h", COLORS[0], |x| x.h)],
                levels: vec![(0.0, "h = 0".into())],
            }],
        ),
    ));
    let force_unit = if dims == 3 { "N" } else { "m/s^2" };
    let force_panels: Vec<Panel> = (0..dims)
        .map(|i| Panel {
            title: format!("{} axis", AXES[i]),
            x_label: "t [s]".into(),
            y_label: format!("force [{force_unit}]"),
            series: vec![
                series(samples, "F_mod", COLORS[1], |x| x.f_mod[i]),
                series(samples, "F_ext", COLORS[2], |x| x.f_ext[i]).dashed(),
                series(samples, "commanded", COLORS[0], |x| x.force[i]),
            ],
            levels: vec![],
        })
        .collect();
    let name = if dims == 3 { "forces.svg" } else { "input.svg" };
    let title = if dims == 3 {
        format!("{}: forces (Fig. 6, 13)", s.id)
    } else {
        format!("{}: input (Fig. 3)", s.id)
    };
    out.push((name.into(), chart(&title, &force_panels)));
    if dims == 3 {
        out.push((
            "velocity.svg".into(),
            chart(
                &format!("{}: velocity (Fig. 7)", s.id),
                &[Panel {
                    title: "flange velocity".into(),
                    x_label: "t [s]".into(),
                    y_label: "v [m/s]".into(),
                    series: (0..3)
                        .map(|i| series(samples, AXES[i], COLORS[i], |x| x.velocity[i]))
                        .collect(),
                    levels: vec![],
                }],
            ),
        ));
    }
    let axis_panels: Vec<Panel> = (0..dims)
        .map(|i| Panel {
            title: format!("{} axis", AXES[i]),
            x_label: "t [s]".into(),
            y_label: "position [m]".into(),
            series: vec![
                series(samples, "controlled", COLORS[0], |x| x.position[i]),
                series(samples, "nominal", COLORS[5], |x| x.nominal[i]).dashed(),
                series(samples, "reference", COLORS[2], |x| x.reference[i]).dashed(),
            ],
            levels: vec![],
        })
        .collect();
    out.push((
        "trajectory.svg".into(),
        chart(
            &format!("{}: trajectory against the nominal (Fig. 8)", s.id),
            &axis_panels,
        ),
    ));
    out
}

/// Metrics of a run of `s`.
pub fn metrics(s: &Scenario, r: &RunResult) -> Metrics {
    compute(&s.id, r, s.control_period)
}

/// Writes log.csv, metrics.json and the figures into `dir`.
pub fn write(
    dir: &Path,
    s: &Scenario,
    r: &RunResult,
    extra: Option<serde_json::Value>,
) -> Result<Metrics, SimError> {
    std::fs::create_dir_all(dir).map_err(|source| SimError::Write {
        path: dir.to_owned(),
        source,
    })?;
    let put = |name: &str, text: &str| {
        std::fs::write(dir.join(name), text).map_err(|source| SimError::Write {
            path: dir.join(name),
            source,
        })
    };
    put("log.csv", &csv(&r.samples))?;
    let m = metrics(s, r);
    let mut json = serde_json::to_value(&m)?;
    if let Some(obj) = json.as_object_mut() {
        // the plant the run was simulated with (the controller's model has no friction)
        obj.insert("plant_friction".into(), s.plant_friction.name().into());
        if let Some(e) = extra.as_ref().and_then(|e| e.as_object()) {
            obj.extend(e.clone());
        }
    }
    put("metrics.json", &serde_json::to_string_pretty(&json)?)?;
    for (name, svg) in figures(s, r) {
        put(&name, &svg)?;
    }
    Ok(m)
}
