//! Every check of the spec, each on its boundary: the first problem found,
//! with its key and line, or the problem a valid spec gives.

use super::validate::load_str;
use crate::problem::{CodeChoice, OrderingChoice, Problem};

/// Lines 1-7; tables appended after it start at line 8.
const GOOD: &str =
    "name = \"ok\"\nhorizon = 3\nstates = 2\ninputs = 1\n[cost]\nstate = [1, 2]\ninput = [0.5]\n";

fn with(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    GOOD.replacen(from, to, 1)
}

fn first(text: &str) -> String {
    match load_str(text, "spec.toml") {
        Ok(_) => String::new(),
        Err(e) => e.diagnostics[0].to_string(),
    }
}

fn accepted(text: &str) -> Problem {
    load_str(text, "spec.toml").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn refused(text: &str, expected: &str) {
    let found = first(text);
    assert!(
        found.starts_with(expected),
        "expected `{expected}`, found `{found}` for\n{text}"
    );
}

#[test]
fn names_must_be_snake_case_identifiers_and_not_keywords() {
    for bad in ["Ok", "9lives", "a-b", "", "_", "\u{e9}t\u{e9}", "ok!"] {
        refused(&with("\"ok\"", &format!("\"{bad}\"")), "line 1: `name`: ");
    }
    for keyword in ["fn", "gen", "try", "self", "type"] {
        refused(
            &with("\"ok\"", &format!("\"{keyword}\"")),
            "line 1: `name`: ",
        );
        assert!(first(&with("\"ok\"", &format!("\"{keyword}\""))).contains("is a Rust keyword"));
    }
    for good in ["_ok", "ok9", "a_b_c", "x"] {
        assert_eq!(accepted(&with("\"ok\"", &format!("\"{good}\""))).name, good);
    }
}

#[test]
fn sizes_are_counts_with_their_minimum() {
    refused(
        &with("horizon = 3", "horizon = 0"),
        "line 2: `horizon`: must be at least 1, found 0",
    );
    refused(
        &with("states = 2", "states = -1"),
        "line 3: `states`: must be at least 1, found -1",
    );
    refused(
        &with("inputs = 1", "inputs = 0"),
        "line 4: `inputs`: must be at least 1, found 0",
    );
    let p = accepted(&with("horizon = 3", "horizon = 1"));
    assert_eq!((p.horizon, p.states, p.inputs), (1, 2, 1));
    let rows = |n: &str| format!("{GOOD}[constraints]\nstate_rows = {n}\n");
    refused(
        &rows("-1"),
        "line 9: `constraints.state_rows`: must be at least 0, found -1",
    );
    assert_eq!(accepted(&rows("0")).state_rows, 0);
    assert_eq!(accepted(&rows("2")).state_rows, 2);
}

#[test]
fn the_unrolled_size_is_bounded_at_4000_variables() {
    // N (NX + NU) = 800 * 5 = 4000 is the largest accepted
    let at = with("horizon = 3", "horizon = 800").replace("states = 2", "states = 4");
    let at = at.replace("state = [1, 2]", "state = [1, 2, 3, 4]");
    assert_eq!(accepted(&at).horizon, 800);
    let over = at.replace("horizon = 800", "horizon = 801");
    refused(
        &over,
        "line 2: `horizon`: horizon * (states + inputs) = 4005 is more than",
    );
}

#[test]
fn weights_are_diagonals_or_full_symmetric_positive_definite_matrices() {
    let state = |v: &str| with("state = [1, 2]", &format!("state = {v}"));
    refused(
        &state("1"),
        "line 6: `cost.state`: expected 2 numbers (a diagonal) or 2 rows",
    );
    refused(
        &state("[1]"),
        "line 6: `cost.state`: expected 2 numbers, found 1",
    );
    refused(
        &state("[1, \"x\"]"),
        "line 6: `cost.state[1]`: expected a number, found string",
    );
    refused(
        &state("[1, nan]"),
        "line 6: `cost.state[1]`: NaN is not finite",
    );
    refused(
        &state("[inf, 1]"),
        "line 6: `cost.state[0]`: inf is not finite",
    );
    refused(
        &state("[[1, 0], [0, 1], [0, 0]]"),
        "line 6: `cost.state`: expected 2 rows, found 3",
    );
    refused(
        &state("[[1, 0], 5]"),
        "line 6: `cost.state[1]`: expected a row of numbers",
    );
    refused(
        &state("[[1, 0], [0]]"),
        "line 6: `cost.state[1]`: expected 2 numbers, found 1",
    );
    refused(
        &state("[[1, 2], [2, 1]]"),
        "line 6: `cost.state`: not positive definite (Cholesky pivot 1 is -3, not positive)",
    );
    refused(
        &state("[0, 1]"),
        "line 6: `cost.state`: not positive definite (Cholesky pivot 0",
    );
    refused(
        &state("[1, -1]"),
        "line 6: `cost.state`: not positive definite (Cholesky pivot 1",
    );
    refused(
        &state("[1, 1e-15]"),
        "line 6: `cost.state`: not positive definite to working precision (Cholesky pivot 1 is 1e-15, at most 1e-14 (1 + |[1][1]|))",
    );
    // folded into 2 Q, 1e308 overflowed, and the generator panicked (fuzz-spec)
    refused(
        &state("[1e308, 1]"),
        "line 6: `cost.state[0]`: 1e308 is beyond 1e150 in magnitude",
    );
    refused(
        &state("[[1, 0], [0, -2e200]]"),
        "line 6: `cost.state[1][1]`: -2e200 is beyond 1e150 in magnitude",
    );
    accepted(&state("[1e150, 1]"));
    refused(
        &state("[[1, 0.5], [0.5001, 1]]"),
        "line 6: `cost.state`: not symmetric: entry [1][0] = 0.5001 but [0][1] = 0.5",
    );
    // symmetric to rounding, and a full positive definite matrix
    let p = accepted(&state("[[2, 0.5], [0.50000000000001, 1]]"));
    assert_eq!(p.state_weight[0], vec![2.0, 0.5]);
    assert_eq!(p.state_weight[1][1], 1.0);
    // the symmetry tolerance is 1e-12 (1 + the larger entry): absolute near 0, relative when large
    assert_eq!(
        accepted(&state("[[1, 0.001], [0.0010000000005, 1]]")).state_weight[0][1],
        0.001
    );
    refused(
        &state("[[1, 0.001], [0.001000000002, 1]]"),
        "line 6: `cost.state`: not symmetric",
    );
    assert_eq!(
        accepted(&state("[[1e4, 1000], [1000.0000000001, 1e4]]")).state_weight[0][0],
        1e4
    );
    refused(
        &state("[[1e4, 1000], [1000.00000001, 1e4]]"),
        "line 6: `cost.state`: not symmetric",
    );
    // 3 x 3, where the factor's off-diagonal updates matter: L L' with L
    // all ones below the diagonal is accepted, the same with equal last rows refused
    let three = |m: &str| {
        with("states = 2", "states = 3").replace("state = [1, 2]", &format!("state = {m}"))
    };
    accepted(&three("[[1, 1, 1], [1, 2, 2], [1, 2, 3]]"));
    refused(
        &three("[[1, 1, 1], [1, 2, 2], [1, 2, 2]]"),
        "line 6: `cost.state`: not positive definite (Cholesky pivot 2",
    );
    // a pivot is small relative to its diagonal entry: 1e-7 left of 1e8 is refused
    refused(
        &state("[[1e4, 1e6], [1e6, 100000000.0000001]]"),
        "line 6: `cost.state`: not positive definite to working precision (Cholesky pivot 1 is 1.04",
    );
    let p = accepted(&state("[1e-12, 3]"));
    assert_eq!(p.state_weight, vec![vec![1e-12, 0.0], vec![0.0, 3.0]]);
    // integers are numbers; the input weight is checked alike
    assert_eq!(
        accepted(&with("[0.5]", "[2]")).input_weight,
        vec![vec![2.0]]
    );
    refused(
        &with("[0.5]", "[-0.5]"),
        "line 7: `cost.input`: not positive definite",
    );
}

#[test]
fn the_terminal_weight_defaults_to_the_state_weight() {
    let p = accepted(&format!("{GOOD}terminal = [[3, 1], [1, 2]]\n"));
    assert_eq!(p.terminal_weight, vec![vec![3.0, 1.0], vec![1.0, 2.0]]);
    assert_eq!(p.state_weight, vec![vec![1.0, 0.0], vec![0.0, 2.0]]);
    refused(
        &format!("{GOOD}terminal = [1]\n"),
        "line 8: `cost.terminal`: expected 2 numbers, found 1",
    );
    let p = accepted(GOOD);
    assert_eq!(p.terminal_weight, p.state_weight);
}

#[test]
fn dynamics_and_constraint_layouts_are_read() {
    let p = accepted(&format!(
        "{GOOD}[dynamics]\ntime_varying = true\naffine = true\n"
    ));
    assert!(p.time_varying && p.affine);
    let p = accepted(&format!("{GOOD}[dynamics]\naffine = true\n"));
    assert!(!p.time_varying && p.affine);
    let p = accepted(GOOD);
    assert!(!p.time_varying && !p.affine && !p.per_stage_constraints);
    let layout = |m: &str| format!("{GOOD}[constraints]\nstate_rows = 1\nstate_matrix = \"{m}\"\n");
    assert!(accepted(&layout("per_stage")).per_stage_constraints);
    assert!(!accepted(&layout("shared")).per_stage_constraints);
    refused(
        &layout("each"),
        "line 10: `constraints.state_matrix`: expected \"shared\" or \"per_stage\", found \"each\"",
    );
}

#[test]
fn bounds_come_in_pairs_with_lower_below_upper() {
    let bounds = |lo: &str, hi: &str| {
        format!("{GOOD}[constraints]\ninput_lower = {lo}\ninput_upper = {hi}\n")
    };
    let p = accepted(&bounds("[-1]", "[2]"));
    let b = p.input_bounds.expect("bounds");
    assert_eq!((b.lower, b.upper), (vec![-1.0], vec![2.0]));
    refused(
        &bounds("[1]", "[1]"),
        "line 9: `constraints.input_lower[0]`: lower bound 1 is not below upper bound 1",
    );
    refused(
        &bounds("[2]", "[1]"),
        "line 9: `constraints.input_lower[0]`: lower bound 2 is not below upper bound 1",
    );
    refused(
        &bounds("[-1, 0]", "[1]"),
        "line 9: `constraints.input_lower`: expected 1 numbers, found 2",
    );
    refused(
        &bounds("[-1]", "[nan]"),
        "line 10: `constraints.input_upper[0]`: NaN is not finite",
    );
    refused(
        &bounds("-1", "[1]"),
        "line 9: `constraints.input_lower`: expected a list of 1 numbers",
    );
    refused(
        &format!("{GOOD}[constraints]\ninput_upper = [1]\n"),
        "line 9: `constraints.input_upper`: given without `input_lower`",
    );
    refused(
        &format!("{GOOD}[constraints]\ninput_lower = [1]\n"),
        "line 9: `constraints.input_lower`: given without `input_upper`",
    );
    assert!(accepted(&format!("{GOOD}[constraints]\nstate_rows = 1\n"))
        .input_bounds
        .is_none());
}

#[test]
fn soft_weights_are_positive_and_finite() {
    let soft = |extra: &str| format!("{GOOD}[constraints]\nstate_rows = 1\n{extra}");
    for bad in ["-1", "inf", "nan"] {
        refused(
            &soft(&format!("soft_penalty = {bad}\n")),
            "line 10: `constraints.soft_penalty`: must be positive and finite",
        );
    }
    refused(
        &soft("soft_penalty = 10\nsoft_quadratic = 1e308\n"),
        "line 11: `constraints.soft_quadratic`: 1e308 is beyond 1e150 in magnitude",
    );
    refused(
        &soft("soft_penalty = 1e200\n"),
        "line 10: `constraints.soft_penalty`: 1e200 is beyond 1e150 in magnitude",
    );
    refused(
        &soft("soft_penalty = 10\nsoft_quadratic = 0\n"),
        "line 11: `constraints.soft_quadratic`: must be positive and finite, found 0",
    );
    let p = accepted(&soft("soft_penalty = 10\nsoft_quadratic = 0.25\n"));
    let s = p.soft_rows.expect("soft");
    assert_eq!((s.linear, s.quadratic), (10.0, 0.25));
    let p = accepted(&soft("soft_penalty = 1e-3\n"));
    assert_eq!(p.soft_rows.expect("soft").linear, 1e-3);
    assert!(accepted(&soft("")).soft_rows.is_none());
}

#[test]
fn solver_settings_keep_their_ranges() {
    let solver = |line: &str| format!("{GOOD}[solver]\n{line}\n");
    for (line, expected) in [
        ("max_iterations = 0", "line 9: `solver.max_iterations`: must be between 1 and 1000, found 0"),
        ("max_iterations = 1001", "line 9: `solver.max_iterations`: must be between 1 and 1000, found 1001"),
        ("max_iterations = -3", "line 9: `solver.max_iterations`: must be between 1 and 1000, found -3"),
        ("tolerance = 0.0", "line 9: `solver.tolerance`: must be a number in (0, 1), found 0"),
        ("tolerance = 1.0", "line 9: `solver.tolerance`: must be a number in (0, 1), found 1"),
        ("tolerance = -1e-9", "line 9: `solver.tolerance`: must be a number in (0, 1)"),
        ("tolerance = nan", "line 9: `solver.tolerance`: must be a number in (0, 1), found NaN"),
        ("refinement_steps = 21", "line 9: `solver.refinement_steps`: must be between 0 and 20, found 21"),
        ("refinement_steps = -1", "line 9: `solver.refinement_steps`: must be between 0 and 20, found -1"),
        ("regularisation = 0.01", "line 9: `solver.regularisation`: must be a number in (0, 0.01), found 0.01"),
        ("regularisation = 0.0", "line 9: `solver.regularisation`: must be a number in (0, 0.01), found 0"),
        ("regularisation = inf", "line 9: `solver.regularisation`: must be a number in (0, 0.01), found inf"),
        ("infeasibility_radius = 0.0", "line 9: `solver.infeasibility_radius`: must be a number in (0, 1e150], found 0e0"),
        ("infeasibility_radius = -5.0", "line 9: `solver.infeasibility_radius`: must be a number in (0, 1e150], found -5e0"),
        ("infeasibility_radius = 1e200", "line 9: `solver.infeasibility_radius`: must be a number in (0, 1e150], found 1e200"),
        ("infeasibility_radius = nan", "line 9: `solver.infeasibility_radius`: must be a number in (0, 1e150], found NaN"),
        ("code = \"rolled\"", "line 9: `solver.code`: expected \"auto\", \"unrolled\" or \"looped\", found \"rolled\""),
        ("ordering = \"amd\"", "line 9: `solver.ordering`: expected \"auto\", \"min_degree\""),
    ] {
        refused(&solver(line), expected);
    }
    let s = |line: &str| accepted(&solver(line)).settings;
    assert_eq!(s("max_iterations = 1").max_iterations, 1);
    assert_eq!(s("max_iterations = 1000").max_iterations, 1000);
    assert_eq!(s("tolerance = 0.5").tolerance, 0.5);
    assert_eq!(s("refinement_steps = 0").refinement_steps, 0);
    assert_eq!(s("refinement_steps = 20").refinement_steps, 20);
    assert_eq!(s("regularisation = 0.009").regularisation, 0.009);
    assert_eq!(
        s("infeasibility_radius = 1e3").infeasibility_radius,
        Some(1e3)
    );
    assert_eq!(s("code = \"looped\"").code, CodeChoice::Looped);
    assert_eq!(s("ordering = \"schur\"").ordering, OrderingChoice::Schur);
    let d = accepted(GOOD).settings;
    assert_eq!(
        (d.max_iterations, d.tolerance, d.refinement_steps),
        (30, 1e-9, 0)
    );
    assert_eq!(d.regularisation, 1e-14);
    assert_eq!(d.infeasibility_radius, None);
}

#[test]
fn unknown_keys_and_wrong_types_name_their_line() {
    refused(&with("input = [0.5]", "inputs = [0.5]"), "line 7: ");
    assert!(first(&with("input = [0.5]", "inputs = [0.5]")).contains("unknown field `inputs`"));
    refused(&with("horizon = 3", "horizon = \"3\""), "line 2: ");
    refused(&format!("{GOOD}[solver]\nspeed = 1\n"), "line 9: ");
}
