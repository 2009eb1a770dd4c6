//! User instances: a JSON list of parameter sets in the layout of `Params`.

use super::Instance;
use crate::problem::{Matrix, Problem};

pub(crate) fn json_number(x: &serde_json::Value) -> Result<f64, String> {
    match x {
        serde_json::Value::Number(n) => n.as_f64().ok_or_else(|| "not a number".to_owned()),
        // JSON has no NaN: "NaN", "inf" and "-inf" are accepted as strings.
        serde_json::Value::String(t) => t
            .parse::<f64>()
            .map_err(|_| format!("\"{t}\" is not a number")),
        other => Err(format!("expected a number, found {other}")),
    }
}

pub(crate) fn json_vector(v: &serde_json::Value, len: usize) -> Result<Vec<f64>, String> {
    let items = v
        .as_array()
        .ok_or(format!("expected a list of {len} numbers"))?;
    if items.len() != len {
        return Err(format!("expected {len} numbers, found {}", items.len()));
    }
    items.iter().map(json_number).collect()
}

pub(crate) fn json_matrix(
    v: &serde_json::Value,
    rows: usize,
    cols: usize,
) -> Result<Matrix, String> {
    let items = v
        .as_array()
        .ok_or(format!("expected {rows} rows of {cols} numbers"))?;
    if items.len() != rows {
        return Err(format!(
            "expected {rows} rows of {cols} numbers, found {} rows",
            items.len()
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(r, row)| json_vector(row, cols).map_err(|e| format!("row {r}: {e}")))
        .collect()
}

pub(crate) fn json_stack(
    v: &serde_json::Value,
    count: usize,
    rows: usize,
    cols: usize,
) -> Result<Vec<Matrix>, String> {
    let items = v
        .as_array()
        .ok_or(format!("expected {count} matrices of {rows} x {cols}"))?;
    if items.len() != count {
        return Err(format!(
            "expected {count} matrices of {rows} x {cols}, found {}",
            items.len()
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(k, m)| json_matrix(m, rows, cols).map_err(|e| format!("matrix {k}: {e}")))
        .collect()
}

/// Parses a params file: a JSON list of objects with the fields of the
/// generated `Params` (`phi`, `gamma`, `c` when affine, `x0`, `x_ref`,
/// `u_ref`, `a` and `b` when NC > 0, `u_prev` with input-rate rows), nested as in the contract. Errors name
/// the entry and the field.
pub fn parse_params(p: &Problem, text: &str) -> Result<Vec<Instance>, String> {
    let doc: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let entries = doc
        .as_array()
        .ok_or("expected a JSON list of parameter sets")?;
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let mut out = Vec::with_capacity(entries.len());
    for (k, e) in entries.iter().enumerate() {
        let obj = e
            .as_object()
            .ok_or(format!("entry {k}: expected an object"))?;
        let mut allowed = vec!["phi", "gamma", "x0", "x_ref", "u_ref"];
        if p.affine {
            allowed.push("c");
        }
        if nc > 0 {
            allowed.extend(["a", "b"]);
        }
        if p.input_rate.is_some() {
            allowed.push("u_prev");
        }
        if let Some(extra) = obj.keys().find(|key| !allowed.contains(&key.as_str())) {
            return Err(format!(
                "entry {k}: unknown field `{extra}` (expected {})",
                allowed.join(", ")
            ));
        }
        let field = |name: &str| {
            obj.get(name)
                .ok_or(format!("entry {k}: field `{name}` is missing"))
        };
        let at = |name: &str, r: Result<Matrix, String>| {
            r.map_err(|m| format!("entry {k}: field `{name}`: {m}"))
        };
        let stack = |name: &str, r: Result<Vec<Matrix>, String>| {
            r.map_err(|m| format!("entry {k}: field `{name}`: {m}"))
        };
        let mut inst = Instance::default();
        if p.time_varying {
            inst.phi = stack("phi", json_stack(field("phi")?, n, nx, nx))?;
            inst.gamma = stack("gamma", json_stack(field("gamma")?, n, nx, nu))?;
        } else {
            inst.phi = vec![at("phi", json_matrix(field("phi")?, nx, nx))?];
            inst.gamma = vec![at("gamma", json_matrix(field("gamma")?, nx, nu))?];
        }
        if p.affine {
            inst.c = at("c", json_matrix(field("c")?, n, nx))?;
        }
        inst.x0 =
            json_vector(field("x0")?, nx).map_err(|m| format!("entry {k}: field `x0`: {m}"))?;
        inst.x_ref = at("x_ref", json_matrix(field("x_ref")?, n, nx))?;
        inst.u_ref = at("u_ref", json_matrix(field("u_ref")?, n, nu))?;
        if nc > 0 {
            inst.a = if p.per_stage_constraints {
                stack("a", json_stack(field("a")?, n, nc, nx))?
            } else {
                vec![at("a", json_matrix(field("a")?, nc, nx))?]
            };
            inst.b = at("b", json_matrix(field("b")?, n, nc))?;
        } else {
            inst.b = vec![Vec::new(); n];
        }
        if p.input_rate.is_some() {
            inst.u_prev = json_vector(field("u_prev")?, nu)
                .map_err(|m| format!("entry {k}: field `u_prev`: {m}"))?;
        }
        out.push(inst);
    }
    Ok(out)
}

/// Whether any parameter of `inst` is NaN or infinite.
pub fn has_non_finite(inst: &Instance) -> bool {
    let mats = inst
        .phi
        .iter()
        .chain(&inst.gamma)
        .chain(&inst.a)
        .flatten()
        .flatten();
    let vecs = inst
        .c
        .iter()
        .chain(&inst.x_ref)
        .chain(&inst.u_ref)
        .chain(&inst.b)
        .flatten()
        .chain(&inst.x0)
        .chain(&inst.u_prev);
    mats.chain(vecs).any(|v| !v.is_finite())
}
