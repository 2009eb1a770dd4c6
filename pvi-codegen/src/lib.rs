//! # pvi-codegen
//!
//! A spec (horizon, dimensions, weights, constraint layout) in; flat Rust for
//! a primal-dual interior-point solver specialised to that one QP family out.
//!
//! The QP family (solver-contract.md):
//!
//! ```text
//! minimise   sum_{j=1..N} (x_j - xr_j)' Q_j (x_j - xr_j) + sum_{j=0..N-1} (u_j - ur_j)' R (u_j - ur_j)
//! subject to x_{j+1} = Phi_j x_j + Gamma_j u_j + c_j,   j = 0..N-1, x_0 given
//!            A_j x_j <= b_j,                            j = 1..N
//!            u_lo <= u_j <= u_hi                        (when the spec has bounds)
//! ```
//!
//! Generation is a pure function, [`generate`]: checked spec in, source out.
//! [`compile`] and [`Builder`] are the `build.rs` front end, the
//! `pvi-codegen` binary the command-line one.
//!
//! ```no_run
//! // build.rs
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     pvi_codegen::compile("specs/panda_pvi.toml")?;
//!     Ok(())
//! }
//! // src/lib.rs:  include!(concat!(env!("OUT_DIR"), "/panda_pvi.rs"));
//! ```

// Dense linear algebra on small matrices reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

pub mod check;
pub mod emit;
pub mod error;
pub mod expr;
pub mod front;
pub mod harness;
pub mod ir;
pub mod kkt;
pub mod roll;
pub mod spec;
pub mod symbolic;
#[cfg(feature = "verify")]
pub mod verify;

pub use error::{Diagnostic, SpecErrors};
pub use ir::Problem;

use std::path::{Path, PathBuf};

/// Version of the generator, written into every header.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Structure and cost of one generated solver.
#[derive(Clone, Debug)]
pub struct Summary {
    pub name: String,
    pub horizon: usize,
    pub states: usize,
    pub inputs: usize,
    pub state_rows: usize,
    pub primal_variables: usize,
    pub equality_rows: usize,
    pub inequality_rows: usize,
    pub kkt_size: usize,
    /// Nonzeros of the lower triangle of the KKT matrix.
    pub kkt_nonzeros: usize,
    /// Strictly lower nonzeros of the factor L.
    pub factor_nonzeros: usize,
    /// Stored entries of L: runtime values, one slot per distinct value (the
    /// rest are folded constants or repeat an earlier entry's value).
    pub factor_stored: usize,
    pub strategy: &'static str,
    /// Why that strategy: the spec's `ordering`, or `auto`'s reason.
    pub strategy_reason: String,
    /// "unrolled" or "looped" (stages rolled into loops), and why.
    pub code: &'static str,
    /// Every candidate order: (name, nnz(L), flops per factorisation, once per
    /// solve, per iteration, estimated per solve).
    pub candidates: Vec<(&'static str, usize, u64, u64, u64, u64)>,
    pub flops_factor: usize,
    /// Flops once per solve (the W-free part of the factorisation).
    pub flops_setup: usize,
    pub flops_solve: usize,
    pub flops_product: usize,
    pub flops_per_iteration: usize,
    pub max_iterations: u32,
    pub workspace_bytes: usize,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "spec `{}`: N = {}, NX = {}, NU = {}, NC = {}",
            self.name, self.horizon, self.states, self.inputs, self.state_rows
        )?;
        writeln!(
            f,
            "variables: {} primal, {} equality rows, {} inequality rows",
            self.primal_variables, self.equality_rows, self.inequality_rows
        )?;
        writeln!(
            f,
            "KKT: {} x {}, {} nonzeros (lower triangle)",
            self.kkt_size, self.kkt_size, self.kkt_nonzeros
        )?;
        for (name, nnz, flops, setup, dynamic, estimate) in &self.candidates {
            writeln!(
                f,
                "  candidate order {name}: nnz(L) = {nnz}, factorisation {flops} flops ({setup} once per solve, {dynamic} per iteration), about {estimate} flops per solve"
            )?;
        }
        writeln!(
            f,
            "elimination strategy: {} (nnz(L) = {}, {} stored entries after folding constants and sharing repeated values)",
            self.strategy, self.factor_nonzeros, self.factor_stored
        )?;
        writeln!(f, "  chosen by: {}", self.strategy_reason)?;
        writeln!(f, "code: {}", self.code)?;
        writeln!(
            f,
            "flops: once per solve {}, per iteration {} (factorisation part {}, LDL' solve {}, KKT product {})",
            self.flops_setup, self.flops_per_iteration, self.flops_factor, self.flops_solve, self.flops_product
        )?;
        write!(
            f,
            "iteration bound: {}; workspace: {} bytes",
            self.max_iterations, self.workspace_bytes
        )
    }
}

/// One generated solver: the module's tokens, its formatted source, its summary.
#[derive(Clone, Debug)]
pub struct Generated {
    pub tokens: proc_macro2::TokenStream,
    pub source: String,
    pub summary: Summary,
}

/// Parse and check a spec file's text; `origin` names it in messages.
pub fn parse_spec(text: &str, origin: &str) -> Result<Problem, SpecErrors> {
    check::load_str(text, origin)
}

/// Read, parse and check a spec file.
pub fn load(path: impl AsRef<Path>) -> Result<Problem, Error> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io(path.to_owned(), e))?;
    parse_spec(&text, &path.display().to_string()).map_err(Error::Spec)
}

/// The generator: a checked problem in, the module out. Pure.
pub fn generate(p: &Problem) -> Generated {
    let kkt = kkt::Kkt::build(p);
    let (sym, candidates) = symbolic::analyse(p, &kkt);
    let (sym, emitted, code) = choose_code(p, &kkt, sym);
    let stats = &emitted.stats;
    // O(n) vector work per iteration: ~40 flops per KKT row on the full path,
    // ~30 per inequality row on the dual path.
    let vector_work = if stats.dual_iteration_flops.is_some() {
        30 * kkt.num_inequalities
    } else {
        40 * kkt.size
    };
    // Once per solve: the W-free factorisation, and on the dual path two refined
    // H-solves (two solves and a product each) and two KKT products.
    let setup = stats.factor_static_flops
        + if stats.dual_iteration_flops.is_some() {
            2 * (2 * stats.solve_flops + stats.product_flops) + 2 * stats.product_flops
        } else {
            0
        };
    let nl = stats.stored_l.max(1);
    let nk = kkt.size;
    let (nz, ne, ni) = (kkt.num_primal, kkt.num_equalities, kkt.num_inequalities);
    let words = p.num_constraint_matrices() * p.state_rows * (p.states + 1)
        + 2 * nz
        + 2 * ne
        + 6 * ni
        + nl
        + 9 * nk
        + p.horizon * (p.inputs + p.states + p.state_rows)
        + 4;
    let summary = Summary {
        name: p.name.clone(),
        horizon: p.horizon,
        states: p.states,
        inputs: p.inputs,
        state_rows: p.state_rows,
        primal_variables: nz,
        equality_rows: ne,
        inequality_rows: ni,
        kkt_size: nk,
        kkt_nonzeros: kkt.nonzeros(),
        factor_nonzeros: sym.nnz_l,
        factor_stored: stats.stored_l,
        strategy: sym.strategy.name(),
        strategy_reason: strategy_reason(p),
        code,
        candidates: candidates
            .iter()
            .map(|c| {
                (
                    c.strategy.name(),
                    c.nnz_l,
                    c.flops_factor,
                    c.flops_static,
                    c.flops_dynamic,
                    c.flops_estimate,
                )
            })
            .collect(),
        flops_factor: stats.factor_dynamic_flops,
        flops_setup: setup,
        flops_solve: stats.solve_flops,
        flops_product: stats.product_flops,
        flops_per_iteration: stats.flops_per_iteration(p.settings.refinement_steps, vector_work),
        max_iterations: p.settings.max_iterations,
        workspace_bytes: 8 * words,
    };
    let source = format_source(&emitted.tokens, &summary);
    Generated {
        tokens: emitted.tokens,
        source,
        summary,
    }
}

/// Why `symbolic::analyse` took its strategy for `p`, for `check` and the header.
fn strategy_reason(p: &Problem) -> String {
    if p.settings.ordering != ir::OrderingChoice::Auto {
        return "the spec's `ordering`".into();
    }
    let model = if symbolic::finishes(p) {
        format!(
            "the active-set finish ends most solves: {} factorisations and solves on the full path, {} H-solves on the dual path",
            symbolic::FINISH_FACTORISATIONS_ESTIMATE,
            symbolic::DUAL_H_SOLVES_ESTIMATE
        )
    } else {
        format!(
            "no active-set finish (no rows, or soft rows), so {} interior-point iterations",
            symbolic::ITERATIONS_ESTIMATE
        )
    };
    let spread = symbolic::weight_spread(p);
    let range = if spread <= symbolic::RANGE_SPACE_MAX_WEIGHT_SPREAD {
        String::new()
    } else {
        format!(
            "; not the range-space order, the weights' eigenvalues span a ratio of {spread:.1e}, more than {:.0e}",
            symbolic::RANGE_SPACE_MAX_WEIGHT_SPREAD
        )
    };
    format!(
        "auto: the fewest estimated flops per solve, the range-space order within {} times them ({model}){range}",
        symbolic::AUTO_RANGE_SPACE_SLACK
    )
}

/// The code mode of `p.settings.code`, and for `auto` the choice:
/// - for the range-space order, looped: its stages repeat, and on the
///   Panda family (`scaling --ordering range_space --code
///   looped|unrolled`, 2026-12-15, two runs each) looped was as fast or
///   faster at every horizon measured: N = 5 2.8-3.1 against 3.3-3.4 us,
///   N = 10 3.60 against 5.61 us;
/// - for the Schur strategy whose once-per-solve factorisation (H and the
///   rows' coupling) exceeds `AUTO_SCHUR_LOOP_FLOPS`, looped (see there);
/// - unrolled up to `AUTO_LOOP_LINES` lines;
/// - above that, looped if rolling at least halves the file (stages repeat
///   in the stage-wise order and in the Schur strategy's order for looped
///   code, `symbolic::schur_rolling`; a minimum-degree order mostly does not);
/// - for the Schur strategy, looped: its H block (the code every solve
///   runs) rolls in the order of `symbolic::schur_rolling`, while the
///   inequality rows' coupling (triangular in the stages) cannot, so the file
///   never halves; measured on the Panda family, looped was faster at
///   N = 20 (21.5 against 25.0 us median) and at N = 40 solved the inactive
///   instances in 22.2 us against 38.7 (the unrolled code no longer fits the
///   caches);
/// - else, when the order was the generator's choice and the stage-wise
///   order costs at most `AUTO_STAGEWISE_FLOPS` times its flops, the
///   stage-wise order looped: a slightly slower solver in a file of constant
///   size instead of one that grows past what compiles in minutes.
fn choose_code(
    p: &Problem,
    kkt: &kkt::Kkt,
    sym: symbolic::Symbolic,
) -> (symbolic::Symbolic, emit::Emitted, &'static str) {
    match p.settings.code {
        ir::CodeChoice::Unrolled => {
            let e = emit::emit(p, kkt, &sym, false);
            (sym, e, "unrolled")
        }
        ir::CodeChoice::Looped => {
            let (sym, e) = looped(p, kkt, sym);
            (sym, e, "looped")
        }
        ir::CodeChoice::Auto => {
            if sym.strategy == symbolic::Strategy::RangeSpace {
                let (sym, e) = looped(p, kkt, sym);
                return (
                    sym,
                    e,
                    "looped (auto: the range-space order's stages roll, and its looped code measured faster)",
                );
            }
            if sym.strategy == symbolic::Strategy::Schur
                && sym.flops_static > ir::AUTO_SCHUR_LOOP_FLOPS
            {
                let (sym, e) = looped(p, kkt, sym);
                return (
                    sym,
                    e,
                    "looped (auto: the unrolled factorisation would not fit the instruction cache)",
                );
            }
            let first = emit::emit(p, kkt, &sym, false);
            let lines = count_lines(&first.tokens);
            if lines <= ir::AUTO_LOOP_LINES {
                return (sym, first, "unrolled");
            }
            let (rolled, second) = looped(p, kkt, sym.clone());
            let rolled_lines = count_lines(&second.tokens);
            if 2 * rolled_lines <= lines {
                return (rolled, second, "looped (auto: the unrolled file is long)");
            }
            if rolled.strategy == symbolic::Strategy::Schur {
                return (
                    rolled,
                    second,
                    "looped (auto: the unrolled file is long; H's block rolls)",
                );
            }
            if p.settings.ordering == ir::OrderingChoice::Auto
                && sym.strategy != symbolic::Strategy::Stagewise
            {
                let mut forced = p.clone();
                forced.settings.ordering = ir::OrderingChoice::Stagewise;
                let (stagewise, _) = symbolic::analyse(&forced, kkt);
                let finishes = symbolic::finishes(p);
                let affordable = stagewise.flops_estimate(finishes) as f64
                    <= AUTO_STAGEWISE_FLOPS * sym.flops_estimate(finishes) as f64;
                if affordable {
                    let third = emit::emit(p, kkt, &stagewise, true);
                    if 2 * count_lines(&third.tokens) <= lines {
                        return (
                            stagewise,
                            third,
                            "looped, stage-wise order (auto: the fewest-flops order's file is long and does not roll)",
                        );
                    }
                }
            }
            (
                sym,
                first,
                "unrolled (auto: rolling would not halve the file)",
            )
        }
    }
}

/// Looped code for `sym`, in the order that rolls ([`rolling`]).
fn looped(
    p: &Problem,
    kkt: &kkt::Kkt,
    sym: symbolic::Symbolic,
) -> (symbolic::Symbolic, emit::Emitted) {
    let sym = rolling(p, kkt, sym);
    let e = emit::emit(p, kkt, &sym, true);
    (sym, e)
}

/// The symbolic factorisation for looped code: the Schur strategy in its
/// stage order (whose H block rolls), any other unchanged.
fn rolling(p: &Problem, kkt: &kkt::Kkt, sym: symbolic::Symbolic) -> symbolic::Symbolic {
    if sym.strategy == symbolic::Strategy::Schur {
        symbolic::schur_rolling(p, kkt)
    } else {
        sym
    }
}

/// With `code = "auto"`, the stage-wise order replaces a long file that does
/// not roll when it costs at most this many times the flops.
const AUTO_STAGEWISE_FLOPS: f64 = 1.5;

/// Lines of the formatted module, as `format_source` would write them.
fn count_lines(tokens: &proc_macro2::TokenStream) -> usize {
    let file: syn::File = syn::parse2(tokens.clone()).expect("the emitter produces valid Rust");
    prettyplease::unparse(&file).lines().count()
}

/// prettyplease, then the layout markers become comments, under a header.
fn format_source(tokens: &proc_macro2::TokenStream, s: &Summary) -> String {
    let file: syn::File = syn::parse2(tokens.clone()).expect("the emitter produces valid Rust");
    let pretty = prettyplease::unparse(&file);
    let marker = format!("{}!(\"", emit::COMMENT_MARKER);
    let mut out = String::with_capacity(pretty.len() + 1024);
    out.push_str(
        "// This file is @generated by pvi-codegen. Do not edit: edit the spec and rebuild.\n",
    );
    out.push_str(&format!("// generator: pvi-codegen {VERSION}\n"));
    for line in s.to_string().lines() {
        out.push_str("// ");
        out.push_str(line);
        out.push('\n');
    }
    out.push('\n');
    let mut lines = pretty.lines();
    while let Some(line) = lines.next() {
        let trimmed = line.trim_start();
        let indent = &line[..line.len() - trimmed.len()];
        if let Some(rest) = trimmed.strip_prefix(&marker) {
            // one line: `__pvi_comment!("text");`
            out.push_str(&format!("{indent}// {}\n", rest.trim_end_matches("\");")));
        } else if trimmed == format!("{}!(", emit::COMMENT_MARKER) {
            // wrapped by prettyplease: the string on the next line, `);` after it
            let text = lines
                .next()
                .unwrap_or_default()
                .trim()
                .trim_matches('"')
                .to_owned();
            lines.next();
            out.push_str(&format!("{indent}// {text}\n"));
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// Errors of the file-level front ends.
#[derive(Debug)]
pub enum Error {
    Io(PathBuf, std::io::Error),
    Spec(SpecErrors),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Io(p, e) => write!(f, "{}: {e}", p.display()),
            Error::Spec(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for Error {}

/// Generate the solver for one spec into `OUT_DIR/<name>.rs` (from `build.rs`).
///
/// **Arguments**: `spec`, a spec path relative to the crate's manifest directory.
pub fn compile(spec: impl AsRef<Path>) -> Result<Summary, Error> {
    Builder::new().compile(spec)
}

/// Options of the `build.rs` front end, in the style of `prost_build::Config`.
#[derive(Clone, Debug, Default)]
pub struct Builder {
    out_dir: Option<PathBuf>,
    emit_rerun: bool,
}

impl Builder {
    pub fn new() -> Self {
        Builder {
            out_dir: None,
            emit_rerun: true,
        }
    }

    /// Write modules here instead of `$OUT_DIR`.
    pub fn out_dir(&mut self, dir: impl Into<PathBuf>) -> &mut Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// Print `cargo:rerun-if-changed=SPEC` (default: yes).
    pub fn emit_rerun_if_changed(&mut self, yes: bool) -> &mut Self {
        self.emit_rerun = yes;
        self
    }

    /// Generate one spec; the file is `<out_dir>/<name>.rs`, rewritten only if it changed.
    pub fn compile(&self, spec: impl AsRef<Path>) -> Result<Summary, Error> {
        let spec = spec.as_ref();
        if self.emit_rerun {
            println!("cargo:rerun-if-changed={}", spec.display());
        }
        let problem = load(spec)?;
        let generated = generate(&problem);
        let dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => PathBuf::from(std::env::var_os("OUT_DIR").ok_or_else(|| {
                Error::Io(
                    PathBuf::from("$OUT_DIR"),
                    std::io::Error::new(
                        std::io::ErrorKind::NotFound,
                        "OUT_DIR is not set (not in a build script?); use Builder::out_dir",
                    ),
                )
            })?),
        };
        let path = dir.join(format!("{}.rs", problem.name));
        write_if_changed(&path, &generated.source)?;
        Ok(generated.summary)
    }
}

/// Leaves the file's timestamp alone when nothing changed, so dependants do not rebuild.
pub fn write_if_changed(path: &Path, contents: &str) -> Result<(), Error> {
    if std::fs::read_to_string(path).ok().as_deref() == Some(contents) {
        return Ok(());
    }
    std::fs::write(path, contents).map_err(|e| Error::Io(path.to_owned(), e))
}
