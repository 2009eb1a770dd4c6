//! `pvi soak [--minutes M] --out DIR [--log]`: the long run of `sim::soak`,
//! its minutes in DIR/minutes.csv and DIR/soak.md, and with `--log` a
//! log.csv row per control period.

use crate::sim::soak;
use clap::Args;
use std::io::Write as _;
use std::path::PathBuf;

/// `pvi soak`'s arguments.
#[derive(Args, Debug)]
pub struct SoakArgs {
    /// Simulated minutes.
    #[arg(long, value_name = "M", default_value_t = 60.0, value_parser = minutes)]
    pub minutes: f64,
    /// Where minutes.csv, soak.md (and log.csv) go.
    #[arg(long, value_name = "DIR", default_value = "out/soak")]
    pub out: PathBuf,
    /// Also write log.csv, one row per control period.
    #[arg(long)]
    pub log: bool,
}

fn minutes(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(m) if m.is_finite() && m > 0.0 && m <= 24.0 * 60.0 => Ok(m),
        _ => Err("expected minutes, more than 0 and at most a day (1440)".into()),
    }
}

/// Runs the soak: the last minute's line and where the files are.
pub fn run(args: SoakArgs) -> Result<String, String> {
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut file = None;
    if args.log {
        let path = dir.join("log.csv");
        let f = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        file = Some(std::io::BufWriter::new(f));
    }
    if let Some(f) = file.as_mut() {
        writeln!(f, "{}", soak::LOG_HEADER).map_err(|e| e.to_string())?;
    }
    let mut failed = None;
    let mut write = |line: &str| {
        if let Some(f) = file.as_mut() {
            if let Err(e) = writeln!(f, "{line}") {
                failed.get_or_insert(e);
            }
        }
    };
    let minutes = {
        let mut sink: Option<&mut dyn FnMut(&str)> =
            args.log.then_some(&mut write as &mut dyn FnMut(&str));
        soak::run(args.minutes, &mut sink)?
    };
    if let Some(e) = failed {
        return Err(format!("{}: {e}", dir.join("log.csv").display()));
    }
    if let Some(mut f) = file {
        f.flush().map_err(|e| e.to_string())?;
    }
    let mut csv = String::from("minute,ticks,tick_us_median,tick_us_p99,tick_us_max,solve_us_median,solve_us_p99,solve_us_max,non_solved,soft_solved,max_iterations,violations,clearance_min,tracking_rms,f_mod_max,joint_velocity_ratio_max,joint_position_excess_max\n");
    for m in &minutes {
        csv.push_str(&format!(
            "{},{},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{},{},{},{},{:.6},{:.6},{:.3},{:.4},{:.4}\n",
            m.minute,
            m.ticks,
            m.tick_us[0],
            m.tick_us[1],
            m.tick_us[2],
            m.solve_us[0],
            m.solve_us[1],
            m.solve_us[2],
            m.non_solved,
            m.soft_solved,
            m.max_iterations,
            m.violations,
            m.clearance_min,
            m.tracking_rms,
            m.f_mod_max,
            m.joint_velocity_ratio_max,
            m.joint_position_excess_max
        ));
    }
    let csv_path = dir.join("minutes.csv");
    std::fs::write(&csv_path, csv).map_err(|e| format!("{}: {e}", csv_path.display()))?;
    let md_path = dir.join("soak.md");
    let md = format!(
        "# pvi soak --minutes {}\n\n{}",
        args.minutes,
        soak::table(&minutes)
    );
    std::fs::write(&md_path, md).map_err(|e| format!("{}: {e}", md_path.display()))?;
    let ticks: usize = minutes.iter().map(|m| m.ticks).sum();
    let violations: usize = minutes.iter().map(|m| m.violations).sum();
    let no_plan: usize = minutes.iter().map(|m| m.non_solved).sum();
    Ok(format!(
        "soak: {} minutes, {ticks} ticks, {violations} violation samples, {no_plan} ticks without a plan\nwrote {}/minutes.csv and soak.md{}",
        minutes.len(),
        dir.display(),
        if args.log { " and log.csv" } else { "" }
    ))
}
