//! The spec file as written: serde structures that mirror the TOML, with the
//! byte span of every value kept so that the validation can name the line.
//!
//! Nothing here interprets numbers; [`validate`](super::validate) turns a [`SpecFile`] into a
//! validated [`crate::Problem`] and reports every problem at once.

use crate::spec::diagnostic::Diagnostic;
use serde::Deserialize;
use toml::Spanned;

/// A whole spec file (solver-contract.md, "Spec file").
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecFile {
    pub name: Spanned<String>,
    pub horizon: Spanned<i64>,
    pub states: Spanned<i64>,
    pub inputs: Spanned<i64>,
    pub cost: Spanned<CostSection>,
    pub dynamics: Option<Spanned<DynamicsSection>>,
    pub constraints: Option<Spanned<ConstraintsSection>>,
    pub solver: Option<Spanned<SolverSection>>,
}

/// `[cost]`: weights as a diagonal (a list of numbers) or a full matrix
/// (a list of rows). Kept as raw values so that a wrong shape gets a precise
/// message instead of serde's "did not match any variant".
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostSection {
    pub state: Spanned<toml::Value>,
    pub input: Spanned<toml::Value>,
    pub terminal: Option<Spanned<toml::Value>>,
}

/// `[dynamics]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsSection {
    pub time_varying: Option<Spanned<bool>>,
    pub affine: Option<Spanned<bool>>,
}

/// `[constraints]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSection {
    pub state_rows: Option<Spanned<i64>>,
    pub state_matrix: Option<Spanned<String>>,
    pub input_lower: Option<Spanned<toml::Value>>,
    pub input_upper: Option<Spanned<toml::Value>>,
    /// Makes the state rows soft: the exact-penalty weight rho_1 of the slacks (extension).
    pub soft_penalty: Option<Spanned<toml::Value>>,
    /// The quadratic slack weight rho_2 (extension, default 1).
    pub soft_quadratic: Option<Spanned<toml::Value>>,
    /// Input-rate rows |u_j - u_{j-1}| <= delta (extension).
    pub input_rate: Option<Spanned<toml::Value>>,
    /// Their bound between `u_prev` and u_0 (default: `input_rate`).
    pub input_rate_first: Option<Spanned<toml::Value>>,
}

/// `[solver]`: the generator's defaults apply to every key left out.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    pub max_iterations: Option<Spanned<i64>>,
    pub tolerance: Option<Spanned<f64>>,
    /// Iterative-refinement passes per KKT solve (extension).
    pub refinement_steps: Option<Spanned<i64>>,
    /// Static KKT regularisation epsilon (extension).
    pub regularisation: Option<Spanned<f64>>,
    /// Report Infeasible when every feasible point has an entry this large (extension).
    pub infeasibility_radius: Option<Spanned<f64>>,
    /// Elimination strategy: "auto" (default), "min_degree", "stagewise", "schur" or "range_space" (extension).
    pub ordering: Option<Spanned<String>>,
    /// "auto" (default), "unrolled" or "looped" (extension).
    pub code: Option<Spanned<String>>,
}

/// Parse a spec's text. A syntax error, a wrong type, a missing or an
/// unknown key becomes one [`Diagnostic`] with the key and line it concerns.
pub fn parse_spanned(text: &str) -> Result<SpecFile, Diagnostic> {
    toml::from_str(text).map_err(|e: toml::de::Error| {
        let span = e.span();
        let (key, line) = match &span {
            Some(s) => key_at(text, s.start),
            None => (missing_key(e.message()), None),
        };
        Diagnostic {
            key,
            line,
            span,
            message: e.message().trim().to_owned(),
        }
    })
}

/// The dotted key whose line holds `offset`: the `[section]` above it plus the
/// name before `=` on that line.
fn key_at(text: &str, offset: usize) -> (String, Option<usize>) {
    let offset = offset.min(text.len());
    let line_no = text[..offset].matches('\n').count() + 1;
    let mut section = String::new();
    let mut key = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if i + 1 > line_no {
            break;
        }
        if t.starts_with('[') {
            section = t.trim_matches(|c| c == '[' || c == ']').trim().to_owned();
            key.clear();
        }
        if i + 1 == line_no {
            if let Some((k, _)) = t.split_once('=') {
                key = k.trim().to_owned();
            }
        }
    }
    let dotted = match (section.is_empty(), key.is_empty()) {
        (true, _) => key,
        (false, true) => section,
        (false, false) => format!("{section}.{key}"),
    };
    (dotted, Some(line_no))
}

/// serde's "missing field `x`" has no span: take the key from the message.
fn missing_key(message: &str) -> String {
    message
        .split('`')
        .nth(1)
        .map(str::to_owned)
        .unwrap_or_else(|| "<spec>".to_owned())
}
