//! Spec fuzzing: arbitrary bytes and mutations of valid specs through the
//! parser, the checks and the generator, each under `catch_unwind`: an
//! error or a solver must come out, never a panic. Used by
//! `pvi-codegen fuzz-spec` and `tests/spec_fuzz.rs`; not a stable API.

use pvi_stats::Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Seeds when none is given: a spec with rows, bounds and rate rows, one
/// with soft rows and a terminal weight, one time-varying with per-stage rows.
pub const BUILT_IN_SEEDS: [&str; 3] = [
    "name = \"tiny\"\nhorizon = 2\nstates = 2\ninputs = 1\n[cost]\nstate = [1, 2]\ninput = [0.5]\n\
     [constraints]\nstate_rows = 1\ninput_lower = [-1]\ninput_upper = [1]\ninput_rate = [0.5]\n",
    "name = \"soft\"\nhorizon = 4\nstates = 4\ninputs = 2\n[cost]\nstate = [1, 1, 1, 1]\ninput = [0.1, 0.1]\n\
     terminal = [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 2]]\n\
     [constraints]\nstate_rows = 2\nsoft_penalty = 100\n[solver]\ncode = \"looped\"\n",
    "name = \"varying\"\nhorizon = 5\nstates = 2\ninputs = 1\n[cost]\nstate = [1, 1]\ninput = [1]\n\
     [dynamics]\ntime_varying = true\naffine = true\n[constraints]\nstate_rows = 1\n\
     state_matrix = \"per_stage\"\n[solver]\nordering = \"stagewise\"\ntolerance = 1e-8\n",
];

/// Values a mutation may put where a value was.
pub const VALUES: [&str; 24] = [
    "0",
    "-1",
    "1",
    "2",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "99999999999999999999",
    "\"x\"",
    "\"\"",
    "[]",
    "[1]",
    "[[1, 2], [3]]",
    "[nan]",
    "true",
    "{}",
    "1.5",
    "[1, 2, 3, 4, 5, 6]",
    "\"per_stage\"",
    "\"schur\"",
    "[[]]",
];

/// One to three mutations of `text`: a line removed, duplicated, swapped or
/// cut, a value replaced, junk inserted, a key added.
pub fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for _ in 0..1 + rng.below(3) {
        if lines.is_empty() {
            break;
        }
        let i = rng.below(lines.len());
        match rng.below(7) {
            0 => {
                lines.remove(i);
            }
            1 => {
                let line = lines[i].clone();
                lines.insert(rng.below(lines.len() + 1), line);
            }
            2 => {
                // a new value for a key
                if let Some((key, _)) = lines[i].clone().split_once('=') {
                    lines[i] = format!("{key}= {}", rng.pick(&VALUES));
                }
            }
            3 => {
                let j = rng.below(lines.len());
                lines.swap(i, j);
            }
            4 => {
                let cut = rng.below(lines[i].len() + 1);
                lines[i].truncate(cut);
            }
            5 => {
                let junk = *rng.pick(&[
                    "[", "]", "=", "\"", "#", "{", ",", "\u{0}", "é", "[[x]]", "a.b = 1",
                ]);
                let at = rng.below(lines[i].len() + 1);
                if lines[i].is_char_boundary(at) {
                    lines[i].insert_str(at, junk);
                }
            }
            _ => {
                let key = *rng.pick(&[
                    "horizon",
                    "states",
                    "inputs",
                    "state_rows",
                    "soft_penalty",
                    "soft_quadratic",
                    "input_lower",
                    "input_upper",
                    "input_rate",
                    "input_rate_first",
                    "ordering",
                    "code",
                    "max_iterations",
                    "tolerance",
                    "terminal",
                    "time_varying",
                    "unknown_key",
                ]);
                lines.insert(i, format!("{key} = {}", rng.pick(&VALUES)));
            }
        }
    }
    lines.join("\n")
}

/// Up to 300 random bytes, read as UTF-8 with replacement.
pub fn random_bytes(rng: &mut Rng) -> String {
    let len = rng.below(300);
    let bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// What one input did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Refused with diagnostics.
    Refused,
    /// Checked and generated.
    Generated,
    /// Something panicked.
    Panicked,
}

/// Parse, check and (when valid) generate `text`, catching any panic.
pub fn run_one(text: &str) -> Outcome {
    match catch_unwind(AssertUnwindSafe(|| {
        crate::parse_spec(text, "fuzz.toml")
            .ok()
            .map(|p| crate::generate(&p))
            .is_some()
    })) {
        Ok(true) => Outcome::Generated,
        Ok(false) => Outcome::Refused,
        Err(_) => Outcome::Panicked,
    }
}

/// A campaign's counts, and the inputs that panicked.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Random byte strings run.
    pub byte_cases: usize,
    /// Mutated specs run.
    pub mutated_cases: usize,
    /// Inputs (of either kind) that generated a solver.
    pub generated: usize,
    /// Inputs refused with diagnostics.
    pub refused: usize,
    /// The inputs that panicked (must stay empty).
    pub panics: Vec<String>,
}

impl Report {
    fn add(&mut self, text: String, outcome: Outcome) {
        match outcome {
            Outcome::Generated => self.generated += 1,
            Outcome::Refused => self.refused += 1,
            Outcome::Panicked => self.panics.push(text),
        }
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} byte strings and {} mutated specs: {} panics, {} refused with diagnostics, {} generated",
            self.byte_cases,
            self.mutated_cases,
            self.panics.len(),
            self.refused,
            self.generated
        )
    }
}

/// `cases` inputs from `seed`: every other one random bytes, the others
/// mutations of `seeds` in turn (the built-in seeds when empty).
/// `progress(done, report)` is called after each input.
pub fn campaign(
    seeds: &[String],
    cases: usize,
    seed: u64,
    progress: &mut dyn FnMut(usize, &Report),
) -> Report {
    let built_in: Vec<String> = BUILT_IN_SEEDS.iter().map(|s| (*s).to_owned()).collect();
    let seeds = if seeds.is_empty() { &built_in } else { seeds };
    let mut rng = Rng::new(seed);
    let mut report = Report::default();
    for k in 0..cases {
        let text = if k % 2 == 0 {
            report.byte_cases += 1;
            random_bytes(&mut rng)
        } else {
            report.mutated_cases += 1;
            mutate(&seeds[(k / 2) % seeds.len()], &mut rng)
        };
        let outcome = run_one(&text);
        report.add(text, outcome);
        progress(k + 1, &report);
    }
    report
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_built_in_seeds_are_valid_specs() {
        for (i, seed) in super::BUILT_IN_SEEDS.iter().enumerate() {
            assert_eq!(super::run_one(seed), super::Outcome::Generated, "seed {i}");
        }
    }
}
