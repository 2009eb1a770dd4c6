//! Random specs for the fuzzers: ordinary ones for the equivalence tests,
//! and ones at the edges of what the checks accept for `fuzz-spec --kind
//! random-spec`.

use pvi_stats::Rng;

/// A symmetric positive definite n x n weight: a diagonal (half the time)
/// or L L' + I with entries of L in tenths from -1 to 0.9.
fn random_matrix_spd(rng: &mut Rng, n: usize) -> String {
    if rng.chance(0.5) {
        let diag: Vec<String> = (0..n)
            .map(|_| format!("{}", 0.1 + rng.below(100) as f64 / 10.0))
            .collect();
        return format!("[{}]", diag.join(", "));
    }
    // L L' + I with small integer-tenths entries: symmetric positive definite.
    let l: Vec<Vec<f64>> = (0..n)
        .map(|r| {
            (0..n)
                .map(|c| {
                    if c <= r {
                        rng.below(20) as f64 / 10.0 - 1.0
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let rows: Vec<String> = (0..n)
        .map(|r| {
            let row: Vec<String> = (0..n)
                .map(|c| {
                    let v: f64 = (0..n).map(|k| l[r][k] * l[c][k]).sum::<f64>()
                        + if r == c { 1.0 } else { 0.0 };
                    format!("{v:?}")
                })
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

/// A random spec the checks accept, named `fuzz_{index}`. Ordinary
/// (`extreme` false): horizon 1-5, 1-4 states, 1-3 inputs, 0-3 rows, weights
/// of order 1, every option of the contract drawn, small enough to compile
/// and solve many of (tests/spec_fuzz.rs compares them with Clarabel).
/// Extreme: see [`extreme_valid_spec`].
pub fn random_valid_spec(rng: &mut Rng, index: usize, extreme: bool) -> String {
    if extreme {
        return extreme_valid_spec(rng, index);
    }
    let (n, nx, nu, nc) = (
        1 + rng.below(5),
        1 + rng.below(4),
        1 + rng.below(3),
        rng.below(4),
    );
    let mut s = spec_head(rng, index, (n, nx, nu, nc), &mut random_matrix_spd);
    if rng.chance(0.5) {
        let lo: Vec<String> = (0..nu)
            .map(|_| format!("-{}", 10 + rng.below(40)))
            .collect();
        let hi: Vec<String> = (0..nu).map(|_| format!("{}", 10 + rng.below(40))).collect();
        s += &format!(
            "input_lower = [{}]\ninput_upper = [{}]\n",
            lo.join(", "),
            hi.join(", ")
        );
    }
    if nc > 0 && rng.chance(0.3) {
        s += &format!(
            "soft_penalty = {}\nsoft_quadratic = {}\n",
            100 * (1 + rng.below(100)),
            1 + rng.below(10)
        );
    }
    let ordering = rng.pick(&["auto", "min_degree", "stagewise", "schur", "range_space"]);
    let code = rng.pick(&["auto", "unrolled", "looped"]);
    s += &format!("\n[solver]\nmax_iterations = 60\ntolerance = 1e-9\nordering = \"{ordering}\"\ncode = \"{code}\"\n");
    s
}

/// A spec's first part, up to the rows' layout: the name and dimensions,
/// the weights drawn by `weight` (a terminal one 30 % of the time), the
/// dynamics' kind and the rows, per stage 40 % of the time.
fn spec_head(
    rng: &mut Rng,
    index: usize,
    (n, nx, nu, nc): (usize, usize, usize, usize),
    weight: &mut dyn FnMut(&mut Rng, usize) -> String,
) -> String {
    let mut s =
        format!("name = \"fuzz_{index}\"\nhorizon = {n}\nstates = {nx}\ninputs = {nu}\n\n[cost]\n");
    let (state, input) = (weight(rng, nx), weight(rng, nu));
    s += &format!("state = {state}\ninput = {input}\n");
    if rng.chance(0.3) {
        s += &format!("terminal = {}\n", weight(rng, nx));
    }
    s += &format!(
        "\n[dynamics]\ntime_varying = {}\naffine = {}\n\n[constraints]\nstate_rows = {nc}\n",
        rng.chance(0.3),
        rng.chance(0.3)
    );
    if nc > 0 && rng.chance(0.4) {
        s += "state_matrix = \"per_stage\"\n";
    }
    s
}

/// Ten to the power of a uniform draw in [lo, hi).
fn power_of_ten(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    10f64.powf(rng.range(lo, hi))
}

/// A list of `n` entries drawn by `entry`, as TOML.
fn toml_list(n: usize, mut entry: impl FnMut() -> f64) -> String {
    let items: Vec<String> = (0..n).map(|_| format!("{:?}", entry())).collect();
    format!("[{}]", items.join(", "))
}

/// A random spec the checks accept at the edges of what they accept:
/// dimensions up to a horizon of 40, 12 states, 6 inputs and 5 rows (small
/// ones more often), diagonal weights from 1e-13 to 1e150 (the range the
/// checks accept: a pivot above 1e-14 (1 + the entry), at most 1e150
/// folded), input bounds from 1e-6 to 1e100 wide and off centre, rate bounds, soft rows with rho_1 and rho_2 over the same
/// range, and the solver's settings over their whole ranges.
pub fn extreme_valid_spec(rng: &mut Rng, index: usize) -> String {
    let small_to = |rng: &mut Rng, max: usize| {
        let most = rng.below(max);
        1 + rng.below(1 + most)
    };
    let (n, nx, nu) = (small_to(rng, 40), small_to(rng, 12), small_to(rng, 6));
    let nc = rng.below(6);
    // one decade range for the whole spec, so that a spec is as often
    // uniformly scaled as spread
    let (lo, hi) = {
        let a = rng.range(-13.0, 150.0);
        let b = rng.range(-13.0, 150.0);
        (a.min(b), a.max(b) + 1e-3)
    };
    let mut weights = |rng: &mut Rng, dim: usize| toml_list(dim, || power_of_ten(rng, lo, hi));
    let mut s = spec_head(rng, index, (n, nx, nu, nc), &mut weights);
    if rng.chance(0.5) {
        let centre: Vec<f64> = (0..nu)
            .map(|_| rng.normal() * power_of_ten(rng, -3.0, 3.0))
            .collect();
        let width: Vec<f64> = (0..nu).map(|_| power_of_ten(rng, -6.0, 100.0)).collect();
        let mut i = 0;
        let lower = toml_list(nu, || {
            i += 1;
            centre[i - 1] - width[i - 1]
        });
        let mut i = 0;
        let upper = toml_list(nu, || {
            i += 1;
            centre[i - 1] + width[i - 1]
        });
        s += &format!("input_lower = {lower}\ninput_upper = {upper}\n");
    }
    if rng.chance(0.3) {
        s += &format!(
            "input_rate = {}\n",
            toml_list(nu, || power_of_ten(rng, -6.0, 100.0))
        );
        if rng.chance(0.5) {
            s += &format!(
                "input_rate_first = {}\n",
                toml_list(nu, || power_of_ten(rng, -6.0, 100.0))
            );
        }
    }
    if nc > 0 && rng.chance(0.3) {
        s += &format!(
            "soft_penalty = {:?}\nsoft_quadratic = {:?}\n",
            power_of_ten(rng, -150.0, 150.0),
            power_of_ten(rng, -150.0, 150.0)
        );
    }
    let ordering = rng.pick(&["auto", "min_degree", "stagewise", "schur", "range_space"]);
    let code = rng.pick(&["auto", "unrolled", "looped"]);
    s += &format!(
        "\n[solver]\nmax_iterations = {}\ntolerance = {:?}\nordering = \"{ordering}\"\ncode = \"{code}\"\n",
        1 + rng.below(1000),
        power_of_ten(rng, -15.0, -0.01)
    );
    if rng.chance(0.3) {
        s += &format!("refinement_steps = {}\n", rng.below(10));
    }
    if rng.chance(0.3) {
        s += &format!("regularisation = {:?}\n", power_of_ten(rng, -300.0, -1.0));
    }
    if rng.chance(0.3) {
        s += &format!(
            "infeasibility_radius = {:?}\n",
            power_of_ten(rng, -300.0, 150.0)
        );
    }
    s
}
