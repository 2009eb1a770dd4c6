//! `pvi panda --q q1,...,q7 [--qd ...] [--qdd ...] [--locked]`: the model at
//! one state, as JSON, for people debugging a robot.

use crate::panda::operational::{lambda_inv_translational, OperationalSpace};
use crate::panda::{ModelState, Panda};
use nalgebra::{SMatrix, SVector};
use serde_json::{json, Map, Value};

fn matrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Value {
    Value::Array(
        (0..R)
            .map(|i| json!((0..C).map(|j| m[(i, j)]).collect::<Vec<_>>()))
            .collect(),
    )
}

fn vector<const R: usize>(v: &SVector<f64, R>) -> Value {
    json!(v.iter().copied().collect::<Vec<_>>())
}

/// The parsed command line.
struct Request {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    locked: bool,
}

/// `pvi panda`'s arguments.
#[derive(clap::Args, Debug)]
pub struct PandaArgs {
    /// Joint angles q1,...,q7 (rad).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true, value_parser = finite)]
    pub q: Vec<f64>,
    /// Joint velocities [rad/s] (default 0).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = finite)]
    pub qd: Option<Vec<f64>>,
    /// Joint accelerations [rad/s^2] (default 0).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = finite)]
    pub qdd: Option<Vec<f64>>,
    /// The locked model the controller uses (joint 7 held at q7).
    #[arg(long)]
    pub locked: bool,
}

/// A finite number.
fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{}` is not a finite number", text.trim())),
    }
}

fn parse(args: PandaArgs) -> Result<Request, String> {
    let PandaArgs { q, qd, qdd, locked } = args;
    let qd = qd.unwrap_or_else(|| vec![0.0; 7]);
    let qdd = qdd.unwrap_or_else(|| vec![0.0; 7]);
    for (flag, v) in [("--q", &q), ("--qd", &qd), ("--qdd", &qdd)] {
        if v.len() != 7 {
            return Err(format!(
                "{flag}: expected 7 comma-separated values, found {}",
                v.len()
            ));
        }
    }
    Ok(Request { q, qd, qdd, locked })
}

fn common<const N: usize>(
    model: &Panda<N>,
    req: &Request,
    out: &mut Map<String, Value>,
) -> ModelState<N> {
    let q = SVector::<f64, N>::from_iterator(req.q.iter().copied());
    let qd = SVector::<f64, N>::from_iterator(req.qd.iter().copied());
    let qdd = SVector::<f64, N>::from_iterator(req.qdd.iter().copied());
    let s = model.evaluate(&q, &qd);
    out.insert("position".into(), vector(&s.position));
    out.insert("rotation".into(), matrix(&s.rotation));
    out.insert("jacobian".into(), matrix(&s.jacobian));
    out.insert("jacobian_dot".into(), matrix(&s.jacobian_dot));
    out.insert("mass_matrix".into(), matrix(&s.mass_matrix));
    out.insert("coriolis_matrix".into(), matrix(&s.coriolis_matrix));
    out.insert("coriolis_vector".into(), vector(&(s.coriolis_matrix * qd)));
    out.insert("gravity".into(), vector(&s.gravity));
    out.insert(
        "inverse_dynamics".into(),
        vector(&model.inverse_dynamics(&q, &qd, &qdd)),
    );
    out.insert(
        "lambda_inv_translational".into(),
        match lambda_inv_translational(&s) {
            Ok(l) => matrix(&l),
            Err(e) => json!(e.to_string()),
        },
    );
    s
}

/// Runs the command; the JSON text on success, a one-line message on error.
pub fn run(args: PandaArgs) -> Result<String, String> {
    let req = parse(args)?;
    let full = Panda::full();
    for (i, (v, j)) in req.q.iter().zip(&full.params.joints).enumerate() {
        if *v < j.lower || *v > j.upper {
            return Err(format!(
                "--q: joint {} = {v} is outside its limits [{}, {}]",
                i + 1,
                j.lower,
                j.upper
            ));
        }
    }
    let mut out = Map::new();
    if req.locked {
        let mut model = Panda::locked();
        model.locked_angle = req.q[6];
        let req6 = Request {
            q: req.q[..6].to_vec(),
            qd: req.qd[..6].to_vec(),
            qdd: req.qdd[..6].to_vec(),
            locked: true,
        };
        out.insert(
            "model".into(),
            json!(format!("locked: joints 1-6 active, q7 = {}", req.q[6])),
        );
        let s = common(&model, &req6, &mut out);
        match OperationalSpace::compute(&s, OperationalSpace::DEFAULT_MIN_SIGMA) {
            Ok(op) => {
                out.insert("xi_translational".into(), matrix(&op.xi));
                out.insert("jacobian_condition".into(), json!(op.condition));
            }
            Err(e) => {
                out.insert("xi_translational".into(), Value::Null);
                out.insert("operational_space_error".into(), json!(e.to_string()));
            }
        }
    } else {
        out.insert("model".into(), json!("full: joints 1-7 active"));
        common(&full, &req, &mut out);
    }
    Ok(format_object(&out))
}

/// JSON with one key per line and one matrix row per line.
fn format_object(out: &Map<String, Value>) -> String {
    let mut text = String::from("{\n");
    for (i, (key, value)) in out.iter().enumerate() {
        let body = match value {
            Value::Array(rows) if rows.first().is_some_and(Value::is_array) => {
                let rows: Vec<String> = rows.iter().map(Value::to_string).collect();
                format!("[\n    {}\n  ]", rows.join(",\n    "))
            }
            v => v.to_string(),
        };
        let comma = if i + 1 < out.len() { "," } else { "" };
        text.push_str(&format!(
            "  {}: {body}{comma}\n",
            Value::String(key.clone())
        ));
    }
    text.push('}');
    text
}
