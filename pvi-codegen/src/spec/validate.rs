//! Validation: a parsed [`SpecFile`] becomes a [`Problem`], or every problem
//! found is reported at once, each with its key and line.
//!
//! Each check is a small function with a comment saying what goes wrong
//! without it.

use crate::problem::{
    CodeChoice, InputBounds, InputRate, Matrix, OrderingChoice, Problem, Settings, SoftRows,
    MAX_ITERATIONS_RANGE, TOLERANCE_BOUNDS,
};
use crate::spec::diagnostic::{Report, SpecErrors};
use crate::spec::syntax::{self as spec, SpecFile};
use std::ops::Range;
use toml::Spanned;

/// Largest accepted N * (NX + NU): past this the straight-line code stops being
/// a sensible thing to compile.
const MAX_PRIMAL_VARIABLES: usize = 4000;

/// Largest `solver.infeasibility_radius`: the weights' bound, so that the
/// test's product stays far from overflow.
const MAX_INFEASIBILITY_RADIUS: f64 = 1e150;

/// Parse and check a spec's text. `origin` names it in messages (a path).
pub fn load_str(text: &str, origin: &str) -> Result<Problem, SpecErrors> {
    let parsed = spec::parse_spanned(text).map_err(|d| SpecErrors {
        origin: origin.to_owned(),
        diagnostics: vec![d],
    })?;
    let mut report = Report::new(Some(text));
    let problem = check(&parsed, &mut report);
    match problem {
        Some(p) if report.diagnostics.is_empty() => Ok(p),
        _ => Err(SpecErrors {
            origin: origin.to_owned(),
            diagnostics: report.diagnostics,
        }),
    }
}

fn span<T>(s: &Spanned<T>) -> Option<Range<usize>> {
    Some(s.span())
}

/// Check every key; returns `None` when something is wrong (the report says what).
fn check(spec: &SpecFile, report: &mut Report) -> Option<Problem> {
    let name = check_name(&spec.name, report);
    let horizon = check_count(&spec.horizon, "horizon", 1, report);
    let states = check_count(&spec.states, "states", 1, report);
    let inputs = check_count(&spec.inputs, "inputs", 1, report);

    if let (Some(n), Some(nx), Some(nu)) = (horizon, states, inputs) {
        // The emitted code is straight-line: its size grows with N (NX + NU).
        if n.saturating_mul(nx + nu) > MAX_PRIMAL_VARIABLES {
            report.error(
                "horizon",
                span(&spec.horizon),
                format!(
                    "horizon * (states + inputs) = {} is more than this generator unrolls ({MAX_PRIMAL_VARIABLES})",
                    n * (nx + nu)
                ),
            );
        }
    }

    let cost = spec.cost.get_ref();
    let state_weight = states.and_then(|nx| check_weight(&cost.state, "cost.state", nx, report));
    let input_weight = inputs.and_then(|nu| check_weight(&cost.input, "cost.input", nu, report));
    let terminal_weight = match (&cost.terminal, states) {
        (Some(t), Some(nx)) => check_weight(t, "cost.terminal", nx, report),
        (None, _) => state_weight.clone(),
        (Some(_), None) => None,
    };

    let dynamics = spec.dynamics.as_ref().map(|d| d.get_ref());
    let time_varying = dynamics
        .and_then(|d| d.time_varying.as_ref())
        .is_some_and(|v| *v.get_ref());
    let affine = dynamics
        .and_then(|d| d.affine.as_ref())
        .is_some_and(|v| *v.get_ref());

    let constraints = spec.constraints.as_ref().map(|c| c.get_ref());
    let state_rows = match constraints.and_then(|c| c.state_rows.as_ref()) {
        Some(rows) => check_count(rows, "constraints.state_rows", 0, report),
        None => Some(0),
    };
    let per_stage_constraints = match constraints.and_then(|c| c.state_matrix.as_ref()) {
        Some(m) => match m.get_ref().as_str() {
            "shared" => false,
            "per_stage" => true,
            other => {
                report.error(
                    "constraints.state_matrix",
                    span(m),
                    format!("expected \"shared\" or \"per_stage\", found \"{other}\""),
                );
                false
            }
        },
        None => false,
    };
    let input_bounds = match (constraints, inputs) {
        (Some(c), Some(nu)) => check_bounds(c, nu, report),
        _ => None,
    };
    let soft_rows = match (constraints, state_rows) {
        (Some(c), Some(nc)) => check_soft(c, nc, report),
        _ => None,
    };
    let input_rate = match (constraints, inputs) {
        (Some(c), Some(nu)) => check_rate(c, nu, report),
        _ => None,
    };

    let settings = spec
        .solver
        .as_ref()
        .map(|s| check_settings(s.get_ref(), report))
        .unwrap_or_default();

    Some(Problem {
        name: name?,
        horizon: horizon?,
        states: states?,
        inputs: inputs?,
        state_rows: state_rows?,
        state_weight: state_weight?,
        input_weight: input_weight?,
        terminal_weight: terminal_weight?,
        time_varying,
        affine,
        per_stage_constraints,
        input_bounds,
        soft_rows,
        input_rate,
        settings,
    })
}

/// The name becomes `pub mod <name>`: anything but a snake_case identifier
/// that is not a keyword would not compile.
fn check_name(name: &Spanned<String>, report: &mut Report) -> Option<String> {
    let text = name.get_ref();
    let mut chars = text.chars();
    let valid_start = chars
        .next()
        .is_some_and(|c| c.is_ascii_lowercase() || c == '_');
    let valid_rest = text
        .chars()
        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !valid_start || !valid_rest || text == "_" {
        report.error(
            "name",
            span(name),
            format!("\"{text}\" is not a snake_case Rust identifier (lowercase letters, digits, `_`, not starting with a digit)"),
        );
        return None;
    }
    if is_keyword(text) {
        report.error("name", span(name), format!("\"{text}\" is a Rust keyword"));
        return None;
    }
    Some(text.clone())
}

fn is_keyword(s: &str) -> bool {
    const KEYWORDS: &[&str] = &[
        "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn",
        "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
        "return", "self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use",
        "where", "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final",
        "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
    ];
    KEYWORDS.contains(&s)
}

/// Sizes must be counts: a negative or zero horizon has no stages to solve.
fn check_count(v: &Spanned<i64>, key: &str, min: i64, report: &mut Report) -> Option<usize> {
    let n = *v.get_ref();
    if n < min {
        report.error(key, span(v), format!("must be at least {min}, found {n}"));
        return None;
    }
    usize::try_from(n).ok()
}

/// A number from a TOML value (integers are accepted as numbers).
fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A list of `len` finite numbers. Non-finite weights or bounds would be baked
/// into the emitted code as constants and poison every solve.
fn check_vector(
    v: &Spanned<toml::Value>,
    key: &str,
    len: usize,
    report: &mut Report,
) -> Option<Vec<f64>> {
    let toml::Value::Array(items) = v.get_ref() else {
        report.error(key, span(v), format!("expected a list of {len} numbers"));
        return None;
    };
    vector_items(items, key, len, span(v), report)
}

fn vector_items(
    items: &[toml::Value],
    key: &str,
    len: usize,
    at: Option<Range<usize>>,
    report: &mut Report,
) -> Option<Vec<f64>> {
    if items.len() != len {
        report.error(
            key,
            at,
            format!("expected {len} numbers, found {}", items.len()),
        );
        return None;
    }
    let mut out = Vec::with_capacity(len);
    let mut ok = true;
    for (i, item) in items.iter().enumerate() {
        match number(item) {
            Some(x) if x.is_finite() => out.push(x),
            Some(x) => {
                report.error(
                    format!("{key}[{i}]"),
                    at.clone(),
                    format!("{x} is not finite"),
                );
                ok = false;
            }
            None => {
                report.error(
                    format!("{key}[{i}]"),
                    at.clone(),
                    format!("expected a number, found {}", item.type_str()),
                );
                ok = false;
            }
        }
    }
    ok.then_some(out)
}

/// The largest magnitude of a number the generated code multiplies into its
/// constants (a weight, rho_1, rho_2): 2 Q and the static factor's entries
/// are folded at generation time, and 1e308 doubled is no number. 1e150
/// leaves room for a product of two.
pub(crate) const LARGEST_FOLDED: f64 = 1e150;

/// An error for a number beyond [`LARGEST_FOLDED`]; true when it was.
/// `key` is called only then.
fn beyond_folded(
    x: f64,
    key: impl FnOnce() -> String,
    at: Option<Range<usize>>,
    report: &mut Report,
) -> bool {
    let beyond = x.abs() > LARGEST_FOLDED;
    if beyond {
        report.error(
            key(),
            at,
            format!("{x:e} is beyond 1e150 in magnitude: the generated code folds it into constants, where it would overflow"),
        );
    }
    beyond
}

/// A weight: a diagonal (n numbers) or n rows of n numbers, symmetric positive
/// definite. Without positive definiteness the QP is not strictly convex and
/// the fixed elimination order can meet a zero pivot.
fn check_weight(
    v: &Spanned<toml::Value>,
    key: &str,
    n: usize,
    report: &mut Report,
) -> Option<Matrix> {
    let toml::Value::Array(items) = v.get_ref() else {
        report.error(
            key,
            span(v),
            format!("expected {n} numbers (a diagonal) or {n} rows of {n} numbers"),
        );
        return None;
    };
    let full = items.first().is_some_and(|i| i.is_array());
    let matrix: Matrix = if full {
        if items.len() != n {
            report.error(
                key,
                span(v),
                format!("expected {n} rows, found {}", items.len()),
            );
            return None;
        }
        let mut rows = Vec::with_capacity(n);
        for (r, row) in items.iter().enumerate() {
            let toml::Value::Array(row_items) = row else {
                report.error(format!("{key}[{r}]"), span(v), "expected a row of numbers");
                return None;
            };
            rows.push(vector_items(
                row_items,
                &format!("{key}[{r}]"),
                n,
                span(v),
                report,
            )?);
        }
        rows
    } else {
        let diag = vector_items(items, key, n, span(v), report)?;
        (0..n)
            .map(|r| (0..n).map(|c| if r == c { diag[r] } else { 0.0 }).collect())
            .collect()
    };
    let mut beyond = false;
    for (r, row) in matrix.iter().enumerate() {
        for (c, &x) in row.iter().enumerate().filter(|&(c, _)| full || c == r) {
            let at = || {
                if full {
                    format!("{key}[{r}][{c}]")
                } else {
                    format!("{key}[{r}]")
                }
            };
            beyond |= beyond_folded(x, at, span(v), report);
        }
    }
    if beyond {
        return None;
    }
    for r in 0..n {
        for c in 0..r {
            let (a, b) = (matrix[r][c], matrix[c][r]);
            if (a - b).abs() > 1e-12 * (1.0 + a.abs().max(b.abs())) {
                report.error(
                    key,
                    span(v),
                    format!("not symmetric: entry [{r}][{c}] = {a} but [{c}][{r}] = {b}"),
                );
                return None;
            }
        }
    }
    if let Err((j, pivot)) = cholesky_check(&matrix) {
        let why = if pivot > 0.0 {
            format!(
                "not positive definite to working precision (Cholesky pivot {j} is {pivot:e}, \
                 at most {PIVOT_FLOOR:e} (1 + |[{j}][{j}]|))"
            )
        } else {
            format!("not positive definite (Cholesky pivot {j} is {pivot}, not positive)")
        };
        report.error(key, span(v), why);
        return None;
    }
    Some(matrix)
}

/// A weight's Cholesky pivot must be above this times 1 + its diagonal
/// entry: below it the weight is singular within rounding, and the KKT
/// factorisation's pivots with it.
const PIVOT_FLOOR: f64 = 1e-14;

/// Cholesky without storing the factor: Err((index, pivot)) of the first
/// pivot at most PIVOT_FLOOR (1 + |diagonal entry|).
pub(crate) fn cholesky_check(m: &Matrix) -> Result<(), (usize, f64)> {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= PIVOT_FLOOR * (1.0 + m[j][j].abs()) {
            return Err((j, d));
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..n {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / d;
        }
    }
    Ok(())
}

/// Input bounds come in pairs with lower strictly below upper: an interior
/// point method needs a strictly feasible box to start from.
fn check_bounds(
    c: &spec::ConstraintsSection,
    nu: usize,
    report: &mut Report,
) -> Option<InputBounds> {
    match (&c.input_lower, &c.input_upper) {
        (None, None) => None,
        (Some(lo), None) => {
            report.error(
                "constraints.input_lower",
                span(lo),
                "given without `input_upper`: give both bounds or neither",
            );
            None
        }
        (None, Some(hi)) => {
            report.error(
                "constraints.input_upper",
                span(hi),
                "given without `input_lower`: give both bounds or neither",
            );
            None
        }
        (Some(lo), Some(hi)) => {
            let lower = check_vector(lo, "constraints.input_lower", nu, report);
            let upper = check_vector(hi, "constraints.input_upper", nu, report);
            let (lower, upper) = (lower?, upper?);
            let mut ok = true;
            for i in 0..nu {
                if lower[i] >= upper[i] {
                    report.error(
                        format!("constraints.input_lower[{i}]"),
                        span(lo),
                        format!(
                            "lower bound {} is not below upper bound {}",
                            lower[i], upper[i]
                        ),
                    );
                    ok = false;
                }
            }
            ok.then_some(InputBounds { lower, upper })
        }
    }
}

/// One positive, finite number (an integer is accepted).
fn check_positive(v: &Spanned<toml::Value>, key: &str, report: &mut Report) -> Option<f64> {
    match number(v.get_ref()) {
        Some(x) if x.is_finite() && x > 0.0 => Some(x),
        Some(x) => {
            report.error(
                key,
                span(v),
                format!("must be positive and finite, found {x}"),
            );
            None
        }
        None => {
            report.error(
                key,
                span(v),
                format!("expected a number, found {}", v.get_ref().type_str()),
            );
            None
        }
    }
}

/// Soft rows need rows to soften, and positive weights: with rho_1 <= 0 the
/// slack is free and the rows mean nothing; with rho_2 = 0 the slack block of
/// the Hessian is singular and the once-per-solve factor meets a zero pivot.
fn check_soft(c: &spec::ConstraintsSection, nc: usize, report: &mut Report) -> Option<SoftRows> {
    let Some(penalty) = &c.soft_penalty else {
        if let Some(q) = &c.soft_quadratic {
            report.error(
                "constraints.soft_quadratic",
                span(q),
                "given without `soft_penalty`: the rows are soft only when `soft_penalty` is set",
            );
        }
        return None;
    };
    if nc == 0 {
        report.error(
            "constraints.soft_penalty",
            span(penalty),
            "there are no state rows to soften (`state_rows` is 0)",
        );
        return None;
    }
    let folded = |v: &Spanned<toml::Value>, key: &str, report: &mut Report| {
        check_positive(v, key, report)
            .filter(|&x| !beyond_folded(x, || key.to_owned(), span(v), report))
    };
    let linear = folded(penalty, "constraints.soft_penalty", report);
    let quadratic = match &c.soft_quadratic {
        Some(q) => folded(q, "constraints.soft_quadratic", report),
        None => Some(1.0),
    };
    Some(SoftRows {
        linear: linear?,
        quadratic: quadratic?,
    })
}

/// Input-rate rows need a positive delta: with delta = 0 the inputs are
/// pinned to `u_prev` and the box -delta <= u_j - u_{j-1} <= delta has no
/// interior for the interior point to start from.
fn check_rate(c: &spec::ConstraintsSection, nu: usize, report: &mut Report) -> Option<InputRate> {
    let Some(step) = &c.input_rate else {
        if let Some(first) = &c.input_rate_first {
            report.error(
                "constraints.input_rate_first",
                span(first),
                "given without `input_rate`: the rate rows exist only when `input_rate` is set",
            );
        }
        return None;
    };
    let positive = |v: &Spanned<toml::Value>, key: &str, report: &mut Report| {
        let values = check_vector(v, key, nu, report)?;
        let mut ok = true;
        for (i, &x) in values.iter().enumerate() {
            if x <= 0.0 {
                report.error(
                    format!("{key}[{i}]"),
                    span(v),
                    format!("must be positive, found {x}"),
                );
                ok = false;
            }
        }
        ok.then_some(values)
    };
    let step_values = positive(step, "constraints.input_rate", report);
    let first_values = match &c.input_rate_first {
        Some(first) => positive(first, "constraints.input_rate_first", report),
        None => step_values.clone(),
    };
    Some(InputRate {
        step: step_values?,
        first: first_values?,
    })
}

/// Solver settings: a zero iteration bound never solves anything, and a
/// tolerance outside (0, 1) is either unreachable or meaningless.
fn check_settings(s: &spec::SolverSection, report: &mut Report) -> Settings {
    let mut settings = Settings::default();
    if let Some(v) = &s.max_iterations {
        match u32::try_from(*v.get_ref()) {
            Ok(n) if MAX_ITERATIONS_RANGE.contains(&n) => settings.max_iterations = n,
            _ => report.error(
                "solver.max_iterations",
                span(v),
                format!(
                    "must be between {} and {}, found {}",
                    MAX_ITERATIONS_RANGE.start(),
                    MAX_ITERATIONS_RANGE.end(),
                    v.get_ref()
                ),
            ),
        }
    }
    if let Some(v) = &s.tolerance {
        let t = *v.get_ref();
        if t.is_finite() && t > TOLERANCE_BOUNDS.0 && t < TOLERANCE_BOUNDS.1 {
            settings.tolerance = t;
        } else {
            report.error(
                "solver.tolerance",
                span(v),
                format!(
                    "must be a number in ({}, {}), found {t}",
                    TOLERANCE_BOUNDS.0, TOLERANCE_BOUNDS.1
                ),
            );
        }
    }
    if let Some(v) = &s.refinement_steps {
        match u32::try_from(*v.get_ref()) {
            Ok(n) if n <= 20 => settings.refinement_steps = n,
            _ => report.error(
                "solver.refinement_steps",
                span(v),
                format!("must be between 0 and 20, found {}", v.get_ref()),
            ),
        }
    }
    if let Some(v) = &s.regularisation {
        let e = *v.get_ref();
        if e.is_finite() && e > 0.0 && e < 1e-2 {
            settings.regularisation = e;
        } else {
            report.error(
                "solver.regularisation",
                span(v),
                format!("must be a number in (0, 0.01), found {e}"),
            );
        }
    }
    if let Some(v) = &s.infeasibility_radius {
        let r = *v.get_ref();
        if r.is_finite() && r > 0.0 && r <= MAX_INFEASIBILITY_RADIUS {
            settings.infeasibility_radius = Some(r);
        } else {
            report.error(
                "solver.infeasibility_radius",
                span(v),
                format!("must be a number in (0, {MAX_INFEASIBILITY_RADIUS:e}], found {r:e}"),
            );
        }
    }
    if let Some(v) = &s.code {
        match CodeChoice::parse(v.get_ref()) {
            Some(c) => settings.code = c,
            None => report.error(
                "solver.code",
                span(v),
                format!(
                    "expected \"auto\", \"unrolled\" or \"looped\", found \"{}\"",
                    v.get_ref()
                ),
            ),
        }
    }
    if let Some(v) = &s.ordering {
        match OrderingChoice::parse(v.get_ref()) {
            Some(o) => settings.ordering = o,
            None => report.error(
                "solver.ordering",
                span(v),
                format!(
                    "expected \"auto\", \"min_degree\", \"stagewise\", \"schur\" or \"range_space\", found \"{}\"",
                    v.get_ref()
                ),
            ),
        }
    }
    settings
}

#[cfg(test)]
mod tests {
    use super::load_str;

    const GOOD: &str = "name = \"ok\"\nhorizon = 3\nstates = 2\ninputs = 1\n[cost]\nstate = [1, 2]\ninput = [0.5]\n";

    fn problems(text: &str) -> Vec<String> {
        match load_str(text, "spec.toml") {
            Ok(_) => Vec::new(),
            Err(e) => e.diagnostics.iter().map(|d| d.to_string()).collect(),
        }
    }

    #[test]
    fn a_good_spec_gives_its_problem() {
        let p = load_str(GOOD, "spec.toml").expect("valid");
        assert_eq!((p.horizon, p.states, p.inputs, p.state_rows), (3, 2, 1, 0));
        assert_eq!(p.terminal_weight, p.state_weight);
        assert_eq!(p.state_weight, vec![vec![1.0, 0.0], vec![0.0, 2.0]]);
    }

    #[test]
    fn every_problem_is_reported_at_once() {
        let text = "name = \"9lives\"\nhorizon = 0\nstates = 2\ninputs = 1\n[cost]\nstate = [1, -2]\ninput = [0.5, 1]\n[solver]\ntolerance = 2.0\n";
        let found = problems(text);
        assert_eq!(found.len(), 5, "{found:#?}");
        assert!(found[0].starts_with("line 1: `name`"));
        assert!(found[1].starts_with("line 2: `horizon`: must be at least 1"));
        assert!(found[2].starts_with("line 6: `cost.state`: not positive definite"));
        assert!(found[3].starts_with("line 7: `cost.input`: expected 1 numbers, found 2"));
        assert!(found[4].starts_with("line 9: `solver.tolerance`"));
    }

    #[test]
    fn keywords_asymmetry_and_half_bounds_are_refused() {
        let keyword = GOOD.replace("\"ok\"", "\"loop\"");
        assert!(problems(&keyword)[0].contains("is a Rust keyword"));
        let asym = GOOD.replace("state = [1, 2]", "state = [[1, 0.5], [0.4, 1]]");
        assert!(problems(&asym)[0].contains("not symmetric"));
        let half = format!("{GOOD}[constraints]\ninput_lower = [-1]\n");
        assert!(problems(&half)[0].contains("give both bounds or neither"));
        let missing = GOOD.replace("inputs = 1\n", "");
        assert!(problems(&missing)[0].contains("missing field `inputs`"));
    }
}

#[cfg(test)]
mod soft_tests {
    use super::load_str;

    const ROWS: &str = "name = \"ok\"\nhorizon = 3\nstates = 2\ninputs = 1\n[cost]\nstate = [1, 2]\ninput = [0.5]\n[constraints]\nstate_rows = 1\n";

    fn first_problem(text: &str) -> String {
        match load_str(text, "spec.toml") {
            Ok(_) => String::new(),
            Err(e) => e.diagnostics[0].to_string(),
        }
    }

    #[test]
    fn soft_rows_take_their_weights_with_a_default_quadratic() {
        let p = load_str(&format!("{ROWS}soft_penalty = 1000\n"), "spec.toml").expect("valid");
        let soft = p.soft_rows.as_ref().expect("soft");
        assert_eq!((soft.linear, soft.quadratic), (1000.0, 1.0));
        assert_eq!(p.num_primal(), 3 * 3 + 3);
        assert_eq!(p.num_inequalities(), 3 + 3);
        assert_eq!(p.slack_index(1, 0), 9);
    }

    #[test]
    fn bad_soft_weights_name_their_key_and_line() {
        let zero = first_problem(&format!("{ROWS}soft_penalty = 0\n"));
        assert!(
            zero.starts_with("line 10: `constraints.soft_penalty`: must be positive"),
            "{zero}"
        );
        let text = first_problem(&format!("{ROWS}soft_penalty = 1\nsoft_quadratic = \"x\"\n"));
        assert!(
            text.starts_with("line 11: `constraints.soft_quadratic`: expected a number"),
            "{text}"
        );
        let alone = first_problem(&format!("{ROWS}soft_quadratic = 2\n"));
        assert!(alone.contains("given without `soft_penalty`"), "{alone}");
        let no_rows = first_problem(&ROWS.replace("state_rows = 1", "soft_penalty = 5"));
        assert!(no_rows.contains("no state rows to soften"), "{no_rows}");
    }
}

#[cfg(test)]
mod rate_tests {
    use super::load_str;

    const BASE: &str = "name = \"ok\"\nhorizon = 3\nstates = 2\ninputs = 2\n[cost]\nstate = [1, 2]\ninput = [0.5, 0.5]\n[constraints]\n";

    fn problems(extra: &str) -> Vec<String> {
        match load_str(&format!("{BASE}{extra}"), "spec.toml") {
            Ok(_) => Vec::new(),
            Err(e) => e.diagnostics.iter().map(|d| d.to_string()).collect(),
        }
    }

    #[test]
    fn rate_rows_take_a_first_bound_that_defaults_to_the_step() {
        let p = load_str(&format!("{BASE}input_rate = [1, 2.5]\n"), "s.toml").expect("valid");
        let rate = p.input_rate.as_ref().expect("rate rows");
        assert_eq!(
            (rate.step.clone(), rate.first.clone()),
            (vec![1.0, 2.5], vec![1.0, 2.5])
        );
        assert_eq!(p.num_inequalities(), 2 * 3 * 2);
        assert_eq!(p.rate_row_offset(), 0);
        let p = load_str(
            &format!("{BASE}state_rows = 1\ninput_rate = [1, 2]\ninput_rate_first = [0.1, 0.2]\n"),
            "s.toml",
        )
        .expect("valid");
        assert_eq!(
            p.input_rate.as_ref().expect("rate rows").first,
            vec![0.1, 0.2]
        );
        assert_eq!(p.rate_row_offset(), 3);
    }

    #[test]
    fn bad_rate_bounds_name_their_key_and_line() {
        let zero = problems("input_rate = [1, 0]\n");
        assert_eq!(zero.len(), 1, "{zero:?}");
        assert!(
            zero[0].starts_with("line 9: `constraints.input_rate[1]`: must be positive, found 0"),
            "{zero:?}"
        );
        let short = problems("input_rate = [1]\n");
        assert!(
            short[0].starts_with("line 9: `constraints.input_rate`: expected 2 numbers, found 1"),
            "{short:?}"
        );
        let alone = problems("input_rate_first = [1, 1]\n");
        assert!(
            alone[0]
                .starts_with("line 9: `constraints.input_rate_first`: given without `input_rate`"),
            "{alone:?}"
        );
        let first = problems("input_rate = [1, 1]\ninput_rate_first = [-1, \"x\"]\n");
        assert_eq!(first.len(), 1, "{first:?}");
        assert!(
            first[0].starts_with("line 10: `constraints.input_rate_first[1]`: expected a number"),
            "{first:?}"
        );
    }
}
