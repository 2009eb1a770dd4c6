//! The C API of a generated solver: a crate (staticlib and cdylib,
//! `#![no_std]`, panic = abort) around the module, and its header
//! `include/<name>.h`. `pvi-codegen generate SPEC --c-api DIR` writes both.
//!
//! The C structs mirror the Rust `Params` and `Solution` field by field:
//! the same names, shapes (row-major C arrays) and order, every entry a
//! `double`, so a `<name>_params` is a flat array of doubles. A field whose
//! shape has a zero (the rows when NC = 0) has no C counterpart: C has no
//! zero-length arrays. The caller provides the solver's memory; nothing
//! allocates.

use crate::problem::Problem;
use std::fmt::Write as _;

/// One dimension of a field's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dim {
    N,
    Nx,
    Nu,
    Nc,
}

impl Dim {
    fn name(self) -> &'static str {
        match self {
            Dim::N => "N",
            Dim::Nx => "NX",
            Dim::Nu => "NU",
            Dim::Nc => "NC",
        }
    }
    fn size(self, p: &Problem) -> usize {
        match self {
            Dim::N => p.horizon,
            Dim::Nx => p.states,
            Dim::Nu => p.inputs,
            Dim::Nc => p.state_rows,
        }
    }
}

/// A field of `Params` or `Solution`: its name, shape and doc line.
struct Field {
    name: &'static str,
    dims: Vec<Dim>,
    doc: &'static str,
}

impl Field {
    fn new(name: &'static str, dims: &[Dim], doc: &'static str) -> Field {
        Field {
            name,
            dims: dims.to_vec(),
            doc,
        }
    }
    fn exists(&self, p: &Problem) -> bool {
        self.dims.iter().all(|d| d.size(p) > 0)
    }
    /// `[[f64; m::NX]; m::N]`
    fn rust_type(&self) -> String {
        self.dims.iter().rev().fold("f64".to_owned(), |inner, d| {
            format!("[{inner}; m::{}]", d.name())
        })
    }
    /// `name[PANDA_N][PANDA_NX]`
    fn c_declarator(&self, upper: &str) -> String {
        let mut out = self.name.to_owned();
        for d in &self.dims {
            let _ = write!(out, "[{upper}_{}]", d.name());
        }
        out
    }
}

/// The fields of `Params`, in its order (emit/runtime/params.rs).
fn params_fields(p: &Problem) -> Vec<Field> {
    use Dim::*;
    let mut f = Vec::new();
    let stage = |tv: bool, rest: &[Dim]| -> Vec<Dim> {
        let mut d = if tv { vec![N] } else { Vec::new() };
        d.extend_from_slice(rest);
        d
    };
    f.push(Field::new(
        "phi",
        &stage(p.time_varying, &[Nx, Nx]),
        "Phi (`phi[j]` is Phi_j when time-varying)",
    ));
    f.push(Field::new(
        "gamma",
        &stage(p.time_varying, &[Nx, Nu]),
        "Gamma (`gamma[j]` is Gamma_j when time-varying)",
    ));
    if p.affine {
        f.push(Field::new(
            "c",
            &[N, Nx],
            "offsets: `c[j]` is c_j, j = 0..N-1",
        ));
    }
    f.push(Field::new("x0", &[Nx], "initial state x_0"));
    f.push(Field::new(
        "x_ref",
        &[N, Nx],
        "state references: `x_ref[j - 1]` is xr_j",
    ));
    f.push(Field::new(
        "u_ref",
        &[N, Nu],
        "input references: `u_ref[j]` is ur_j",
    ));
    if p.state_rows > 0 {
        f.push(Field::new(
            "a",
            &stage(p.per_stage_constraints, &[Nc, Nx]),
            "state-constraint rows (`a[j - 1]` is A_j when per stage)",
        ));
        f.push(Field::new(
            "b",
            &[N, Nc],
            "right-hand sides: `b[j - 1]` is b_j",
        ));
    }
    if p.input_rate.is_some() {
        f.push(Field::new(
            "u_prev",
            &[Nu],
            "the input applied last, u_{-1}, for the input-rate rows",
        ));
    }
    f
}

/// The array fields of `Solution`, in its order (emit/runtime/types.rs);
/// `objective` and `info` follow.
fn solution_fields(p: &Problem) -> Vec<Field> {
    use Dim::*;
    let mut f = vec![
        Field::new("u", &[N, Nu], "`u[j]` is u_j, j = 0..N-1"),
        Field::new("x", &[N, Nx], "`x[j - 1]` is x_j, j = 1..N"),
        Field::new("y", &[N, Nc], "multipliers (>= 0) of A_j x_j <= b_j"),
        Field::new(
            "y_lower",
            &[N, Nu],
            "multipliers of u_lo <= u_j (zero without input bounds)",
        ),
        Field::new(
            "y_upper",
            &[N, Nu],
            "multipliers of u_j <= u_hi (zero without input bounds)",
        ),
    ];
    if p.soft_rows.is_some() {
        f.push(Field::new("slack", &[N, Nc], "slacks of the soft rows"));
    }
    if p.input_rate.is_some() {
        f.push(Field::new(
            "y_rate_lower",
            &[N, Nu],
            "multipliers of u_j - u_{j-1} >= -delta",
        ));
        f.push(Field::new(
            "y_rate_upper",
            &[N, Nu],
            "multipliers of u_j - u_{j-1} <= delta",
        ));
    }
    f
}

/// The crate's files.
#[derive(Clone, Debug)]
pub struct CApi {
    /// Cargo.toml.
    pub manifest: String,
    /// src/lib.rs: the `extern "C"` functions and the `#[repr(C)]` structs.
    pub lib: String,
    /// `include/<name>.h`.
    pub header: String,
}

/// The C API crate of `p`'s solver; the module itself goes to `src/<name>.rs`.
pub fn c_api(p: &Problem) -> CApi {
    CApi {
        manifest: manifest(p),
        lib: lib(p),
        header: header(p),
    }
}

/// Writes the crate into `dir`: Cargo.toml, src/lib.rs, `src/<name>.rs` and
/// `include/<name>.h`.
pub fn write_c_api(p: &Problem, dir: &std::path::Path) -> Result<(), crate::Error> {
    let api = c_api(p);
    let module = crate::generate(p).source;
    for sub in ["src", "include"] {
        let path = dir.join(sub);
        std::fs::create_dir_all(&path).map_err(|e| crate::Error::Io(path, e))?;
    }
    crate::write_if_changed(&dir.join("Cargo.toml"), &api.manifest)?;
    crate::write_if_changed(&dir.join("src/lib.rs"), &api.lib)?;
    crate::write_if_changed(&dir.join(format!("src/{}.rs", p.name)), &module)?;
    crate::write_if_changed(&dir.join(format!("include/{}.h", p.name)), &api.header)?;
    Ok(())
}

fn manifest(p: &Problem) -> String {
    format!(
        r#"# Generated by pvi-codegen: the C API of `{name}`. Build: cargo build --release
# (target/release/lib{name}.a and lib{name}.so, header include/{name}.h).
[package]
name = "{name}"
version = "0.1.0"
edition = "2021"
publish = false

[lib]
crate-type = ["staticlib", "cdylib"]
path = "src/lib.rs"

[profile.dev]
panic = "abort"

# one link-time-optimised object: the staticlib then holds only what the C
# functions reach, and no object of core that refers to unwinding
[profile.release]
panic = "abort"
lto = true
codegen-units = 1

# not part of an enclosing workspace
[workspace]
"#,
        name = p.name
    )
}

fn lib(p: &Problem) -> String {
    let name = &p.name;
    let struct_fields = |fields: &[Field]| {
        fields
            .iter()
            .filter(|f| f.exists(p))
            .map(|f| {
                format!(
                    "    /// {}\n    pub {}: {},\n",
                    f.doc,
                    f.name,
                    f.rust_type()
                )
            })
            .collect::<String>()
    };
    let params = params_fields(p);
    let solution = solution_fields(p);
    let copy_in: String = params
        .iter()
        .filter(|f| f.exists(p))
        .map(|f| format!("    handle.params.{0} = params.{0};\n", f.name))
        .collect();
    let zero: String = params
        .iter()
        .filter(|f| f.exists(p))
        .map(|f| format!("    params.{0} = rust.{0};\n", f.name))
        .collect();
    let copy_out: String = solution
        .iter()
        .filter(|f| f.exists(p))
        .map(|f| format!("    solution.{0} = s.{0};\n", f.name))
        .collect();
    format!(
        r#"//! The C API of the generated solver `{name}` (pvi-codegen): see
//! include/{name}.h. `#![no_std]`, no allocation: the caller provides the
//! solver's memory.
#![no_std]
#![allow(non_camel_case_types, clippy::missing_safety_doc)]

include!("{name}.rs");

use {name} as m;

/// The parameters, field by field as `{name}::Params`.
#[repr(C)]
pub struct {name}_params {{
{params_struct}}}

/// Solve statistics (`{name}::Info`).
#[repr(C)]
pub struct {name}_info {{
    /// 0 solved, 1 max iterations, 2 infeasible, 3 invalid input.
    pub status: i32,
    /// Newton steps taken.
    pub iterations: i32,
    /// Infinity norm of the primal residual.
    pub primal_residual: f64,
    /// Infinity norm of the dual residual.
    pub dual_residual: f64,
    /// Complementarity s'lam.
    pub gap: f64,
}}

/// The solution, field by field as `{name}::Solution`.
#[repr(C)]
pub struct {name}_solution {{
{solution_struct}    /// The cost at (u, x), constants included.
    pub objective: f64,
    /// How the solve went.
    pub info: {name}_info,
}}

{functions}"#,
        functions = lib_functions(name, &zero, &copy_in, &copy_out),
        params_struct = struct_fields(&params),
        solution_struct = struct_fields(&solution),
    )
}

fn header(p: &Problem) -> String {
    let name = &p.name;
    let upper = name.to_uppercase();
    let fields = |fields: &[Field]| {
        let mut out = String::new();
        for f in fields {
            if f.exists(p) {
                let _ = writeln!(
                    out,
                    "    /** {} */\n    double {};",
                    f.doc,
                    f.c_declarator(&upper)
                );
            } else {
                let _ = writeln!(out, "    /* `{}`: no entries (a zero dimension) */", f.name);
            }
        }
        out
    };
    format!(
        r#"/* Generated by pvi-codegen: the C API of the solver `{name}`.
 * The structs mirror the Rust module's Params and Solution field by field
 * (names, shapes as row-major arrays, order); every entry is a double.
 * The caller provides the solver's memory: nothing allocates. */
#ifndef {upper}_H
#define {upper}_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {{
#endif

#define {upper}_N {n}
#define {upper}_NX {nx}
#define {upper}_NU {nu}
#define {upper}_NC {nc}

#define {upper}_SOLVED 0
#define {upper}_MAX_ITERATIONS 1
#define {upper}_INFEASIBLE 2
#define {upper}_INVALID_INPUT 3

/* {name}_set_settings: accepted, or which setting was refused */
#define {upper}_SETTINGS_OK 0
#define {upper}_SETTINGS_BAD_MAX_ITERATIONS 1
#define {upper}_SETTINGS_BAD_TOLERANCE 2

/** The runtime parameters of one QP instance. */
typedef struct {{
{params}}} {name}_params;

/** Solve statistics. */
typedef struct {{
    /** {upper}_SOLVED, _MAX_ITERATIONS, _INFEASIBLE or _INVALID_INPUT */
    int32_t status;
    /** Newton steps taken */
    int32_t iterations;
    double primal_residual;
    double dual_residual;
    double gap;
}} {name}_info;

/** The solution of one solve. */
typedef struct {{
{solution}    /** the cost at (u, x), constants included */
    double objective;
    {name}_info info;
}} {name}_solution;

/** The solver (opaque; lives in memory the caller provides). */
typedef struct {name}_solver {name}_solver;

/** Bytes of memory a solver needs, and their alignment. */
size_t {name}_solver_bytes(void);
size_t {name}_solver_align(void);
/** A solver in `memory`; NULL when `memory` is NULL or misaligned. */
{name}_solver *{name}_solver_init(void *memory);
/** All parameters zero. */
void {name}_params_default({name}_params *params);
/** Solves; returns the status (also in solution->info.status). Never
 * allocates; a non-finite parameter gives {upper}_INVALID_INPUT. */
int32_t {name}_solve({name}_solver *solver, const {name}_params *params, {name}_solution *solution);
/** {name}_solve, the finish first trying the last solve's active set
 * shifted by `stages` (1 when a stage is the control period, 0 to keep
 * the stages). The same statuses; only the time changes. */
int32_t {name}_solve_warm({name}_solver *solver, const {name}_params *params, {name}_solution *solution, uint32_t stages);
/** Sets the iteration bound (1 to 1000) and the tolerance (in (0, 1)) of
 * the next solves: {upper}_SETTINGS_OK, or the setting refused (the
 * solver keeps its settings; 3 for a NULL solver). */
int32_t {name}_set_settings({name}_solver *solver, uint32_t max_iterations, double tolerance);
/** The settings the next solve uses (the spec's until set). */
void {name}_get_settings(const {name}_solver *solver, uint32_t *max_iterations, double *tolerance);

#ifdef __cplusplus
}}
#endif

#endif /* {upper}_H */
"#,
        n = p.horizon,
        nx = p.states,
        nu = p.inputs,
        nc = p.state_rows,
        params = fields(&params_fields(p)),
        solution = fields(&solution_fields(p)),
    )
}

/// The `extern "C"` functions of src/lib.rs, around the parameter and
/// solution copies.
fn lib_functions(name: &str, zero: &str, copy_in: &str, copy_out: &str) -> String {
    format!(
        r#"/// The solver and its parameters, in the caller's memory.
pub struct {name}_solver {{
    solver: m::Solver,
    params: m::Params,
}}

/// Bytes of memory a solver needs.
#[no_mangle]
pub extern "C" fn {name}_solver_bytes() -> usize {{
    core::mem::size_of::<{name}_solver>()
}}

/// The alignment that memory needs.
#[no_mangle]
pub extern "C" fn {name}_solver_align() -> usize {{
    core::mem::align_of::<{name}_solver>()
}}

/// A solver in `memory` (`{name}_solver_bytes()` bytes, aligned to
/// `{name}_solver_align()`); NULL when `memory` is NULL or misaligned.
#[no_mangle]
pub unsafe extern "C" fn {name}_solver_init(memory: *mut core::ffi::c_void) -> *mut {name}_solver {{
    let at = memory as *mut {name}_solver;
    if at.is_null() || (at as usize) % core::mem::align_of::<{name}_solver>() != 0 {{
        return core::ptr::null_mut();
    }}
    core::ptr::write(at, {name}_solver {{ solver: m::Solver::new(), params: m::Params::default() }});
    at
}}

/// All parameters zero (`Params::default()`).
#[no_mangle]
pub unsafe extern "C" fn {name}_params_default(params: *mut {name}_params) {{
    let Some(params) = params.as_mut() else {{ return }};
    let rust = m::Params::default();
{zero}}}

fn status_code(status: m::Status) -> i32 {{
    match status {{
        m::Status::Solved => 0,
        m::Status::MaxIterations => 1,
        m::Status::Infeasible => 2,
        m::Status::InvalidInput => 3,
    }}
}}

/// Solves; the status (3, invalid input, also for a NULL pointer).
#[no_mangle]
pub unsafe extern "C" fn {name}_solve(
    solver: *mut {name}_solver,
    params: *const {name}_params,
    solution: *mut {name}_solution,
) -> i32 {{
    solve_with(solver, params, solution, None)
}}

/// Solves warm, the active set shifted by `stages`; the status as `{name}_solve`.
#[no_mangle]
pub unsafe extern "C" fn {name}_solve_warm(
    solver: *mut {name}_solver,
    params: *const {name}_params,
    solution: *mut {name}_solution,
    stages: u32,
) -> i32 {{
    solve_with(solver, params, solution, Some(stages as usize))
}}

/// Sets the settings: 0, or 1 / 2 for the refused iteration bound /
/// tolerance, 3 for a NULL solver.
#[no_mangle]
pub unsafe extern "C" fn {name}_set_settings(solver: *mut {name}_solver, max_iterations: u32, tolerance: f64) -> i32 {{
    let Some(handle) = solver.as_mut() else {{ return 3 }};
    match handle.solver.set_settings(m::Settings {{ max_iterations, tolerance }}) {{
        Ok(()) => 0,
        Err(m::SettingsError::MaxIterations(_)) => 1,
        Err(m::SettingsError::Tolerance(_)) => 2,
    }}
}}

/// The settings of the next solve, into the non-NULL pointers.
#[no_mangle]
pub unsafe extern "C" fn {name}_get_settings(solver: *const {name}_solver, max_iterations: *mut u32, tolerance: *mut f64) {{
    let Some(handle) = solver.as_ref() else {{ return }};
    let settings = handle.solver.settings();
    if let Some(out) = max_iterations.as_mut() {{ *out = settings.max_iterations; }}
    if let Some(out) = tolerance.as_mut() {{ *out = settings.tolerance; }}
}}

/// `{name}_solve` and `{name}_solve_warm` (with `warm` stages).
unsafe fn solve_with(
    solver: *mut {name}_solver,
    params: *const {name}_params,
    solution: *mut {name}_solution,
    warm: Option<usize>,
) -> i32 {{
    let (Some(handle), Some(params), Some(solution)) = (solver.as_mut(), params.as_ref(), solution.as_mut()) else {{
        return 3;
    }};
{copy_in}    let s = match warm {{
        Some(stages) => handle.solver.solve_warm_shifted(&handle.params, stages),
        None => handle.solver.solve(&handle.params),
    }};
{copy_out}    solution.objective = s.objective;
    solution.info = {name}_info {{
        status: status_code(s.info.status),
        iterations: s.info.iterations as i32,
        primal_residual: s.info.primal_residual,
        dual_residual: s.info.dual_residual,
        gap: s.info.gap,
    }};
    solution.info.status
}}

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {{
    // `solve` never panics; the handler only makes a no_std library link
    loop {{}}
}}
"#
    )
}
