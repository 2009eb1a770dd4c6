//! Spec fuzzing: arbitrary bytes and mutations of valid specs through the
//! parser, the checks and the generator, each under `catch_unwind`: an
//! error or a solver must come out, never a panic. Used by
//! `pvi-codegen fuzz-spec` and `tests/spec_fuzz.rs`; not a stable API.

mod random_spec;

pub use random_spec::{extreme_valid_spec, random_valid_spec};

use pvi_stats::Rng;
use std::collections::hash_map::DefaultHasher;
use std::collections::HashSet;
use std::hash::{Hash, Hasher};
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

/// What a fuzzed input is: random bytes, a seed spec changed by one kind
/// of mutation (1 to 3 of them), or a random valid spec.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Kind {
    /// Up to 300 random bytes.
    Bytes,
    /// A line removed.
    RemoveLine,
    /// A line duplicated elsewhere.
    DuplicateLine,
    /// A key's value replaced by a hostile one (0, 1e308, nan, inf, "", [], {}, ...).
    NewValue,
    /// Two lines swapped.
    SwapLines,
    /// A line cut short.
    CutLine,
    /// Junk (brackets, quotes, NUL, a table) inserted in a line.
    InsertJunk,
    /// A key (known or not) added with such a value.
    AddKey,
    /// Not a mutation: a random spec the checks accept, at the edges of
    /// what they accept ([`extreme_valid_spec`]).
    RandomSpec,
}

impl Kind {
    /// The mutation kinds, every kind but [`Kind::Bytes`] and [`Kind::RandomSpec`].
    pub const MUTATIONS: [Kind; 7] = [
        Kind::RemoveLine,
        Kind::DuplicateLine,
        Kind::NewValue,
        Kind::SwapLines,
        Kind::CutLine,
        Kind::InsertJunk,
        Kind::AddKey,
    ];
}

/// One to three mutations of `text`, each of a kind drawn from
/// [`Kind::MUTATIONS`].
pub fn mutate(text: &str, rng: &mut Rng) -> String {
    mutate_with(text, rng, &Kind::MUTATIONS)
}

/// One to three mutations of `text`, each of a kind drawn from `kinds`
/// ([`Kind::Bytes`] or [`Kind::RandomSpec`] among them changes nothing).
pub fn mutate_with(text: &str, rng: &mut Rng, kinds: &[Kind]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for _ in 0..1 + rng.below(3) {
        if lines.is_empty() || kinds.is_empty() {
            break;
        }
        let i = rng.below(lines.len());
        match *rng.pick(kinds) {
            Kind::Bytes | Kind::RandomSpec => {}
            Kind::RemoveLine => {
                lines.remove(i);
            }
            Kind::DuplicateLine => {
                let line = lines[i].clone();
                lines.insert(rng.below(lines.len() + 1), line);
            }
            Kind::NewValue => {
                if let Some((key, _)) = lines[i].clone().split_once('=') {
                    lines[i] = format!("{key}= {}", rng.pick(&VALUES));
                }
            }
            Kind::SwapLines => {
                let j = rng.below(lines.len());
                lines.swap(i, j);
            }
            Kind::CutLine => {
                // back to a character's boundary: a line may hold non-ASCII text
                let mut cut = rng.below(lines[i].len() + 1);
                while !lines[i].is_char_boundary(cut) {
                    cut -= 1;
                }
                lines[i].truncate(cut);
            }
            Kind::InsertJunk => {
                let junk = *rng.pick(&[
                    "[", "]", "=", "\"", "#", "{", ",", "\u{0}", "é", "[[x]]", "a.b = 1",
                ]);
                let at = rng.below(lines[i].len() + 1);
                if lines[i].is_char_boundary(at) {
                    lines[i].insert_str(at, junk);
                }
            }
            Kind::AddKey => {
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
    /// Checked, and the same checked spec as an input generated before.
    Repeated,
    /// Something panicked.
    Panicked,
}

/// Parse, check and (when valid) generate `text`, catching any panic.
pub fn run_one(text: &str) -> Outcome {
    run_remembering(text, &mut HashSet::new())
}

/// `run_one`, generating only a checked spec not in `generated` (the
/// hashes of the checked specs generated so far): generation is a pure
/// function of the checked spec, so a spec that generated once generates
/// the same solver again. Parsing and checking run on every input.
fn run_remembering(text: &str, generated: &mut HashSet<u64>) -> Outcome {
    match catch_unwind(AssertUnwindSafe(|| {
        let problem = crate::parse_spec(text, "fuzz.toml").ok()?;
        // Debug prints every field, each float exactly (shortest round trip)
        let mut hasher = DefaultHasher::new();
        format!("{problem:?}").hash(&mut hasher);
        if !generated.insert(hasher.finish()) {
            return Some(Outcome::Repeated);
        }
        crate::generate(&problem);
        Some(Outcome::Generated)
    })) {
        Ok(Some(outcome)) => outcome,
        Ok(None) => Outcome::Refused,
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
    /// Random valid specs run ([`Kind::RandomSpec`]).
    pub random_specs: usize,
    /// Inputs (of either kind) that were valid specs: each distinct checked
    /// spec generated a solver once.
    pub generated: usize,
    /// The distinct checked specs among them, each generated.
    pub distinct: usize,
    /// Inputs refused with diagnostics.
    pub refused: usize,
    /// The inputs that panicked (must stay empty).
    pub panics: Vec<String>,
}

impl Report {
    fn add(&mut self, text: String, outcome: Outcome) {
        match outcome {
            Outcome::Generated => {
                self.generated += 1;
                self.distinct += 1;
            }
            Outcome::Repeated => self.generated += 1,
            Outcome::Refused => self.refused += 1,
            Outcome::Panicked => self.panics.push(text),
        }
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} byte strings and {} mutated specs{}: {} panics, {} refused with diagnostics, {} valid ({} distinct, each generated)",
            self.byte_cases,
            self.mutated_cases,
            if self.random_specs > 0 {
                format!(" and {} random specs", self.random_specs)
            } else {
                String::new()
            },
            self.panics.len(),
            self.refused,
            self.generated,
            self.distinct
        )
    }
}

/// `cases` inputs from `seed`: with no `kind`, every other one random bytes
/// and the others mutations of every kind; with a `kind`, only inputs of
/// that kind. Mutations take `seeds` in turn (the built-in seeds when
/// empty).
/// `progress(done, report)` is called after each input.
pub fn campaign(
    seeds: &[String],
    cases: usize,
    seed: u64,
    kind: Option<Kind>,
    progress: &mut dyn FnMut(usize, &Report),
) -> Report {
    let built_in: Vec<String> = BUILT_IN_SEEDS.iter().map(|s| (*s).to_owned()).collect();
    let seeds = if seeds.is_empty() { &built_in } else { seeds };
    let mut rng = Rng::new(seed);
    let mut report = Report::default();
    let mut generated = HashSet::new();
    for k in 0..cases {
        let bytes = match kind {
            None => k % 2 == 0,
            Some(kind) => kind == Kind::Bytes,
        };
        let text = if bytes {
            report.byte_cases += 1;
            random_bytes(&mut rng)
        } else if kind == Some(Kind::RandomSpec) {
            report.random_specs += 1;
            extreme_valid_spec(&mut rng, k)
        } else {
            report.mutated_cases += 1;
            let only = kind.map(|k| [k]);
            let kinds = only.as_ref().map_or(&Kind::MUTATIONS[..], |k| &k[..]);
            mutate_with(
                &seeds[(report.mutated_cases - 1) % seeds.len()],
                &mut rng,
                kinds,
            )
        };
        let outcome = run_remembering(&text, &mut generated);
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
