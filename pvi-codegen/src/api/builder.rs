//! The `build.rs` front end, in the style of `prost_build::Config`: specs in,
//! modules written to `OUT_DIR`.

use crate::{generate, load, Error, Summary};
use std::path::{Path, PathBuf};

/// Generate the solver for one spec into `OUT_DIR/<name>.rs` (from `build.rs`).
///
/// **Arguments**: `spec`, a spec path relative to the crate's manifest directory.
///
/// ```
/// # let out = std::env::temp_dir().join(format!("pvi-doc-compile-{}", std::process::id()));
/// # std::fs::create_dir_all(&out).unwrap();
/// # std::env::set_var("OUT_DIR", &out); // cargo sets it for a build script
/// // build.rs
/// let summary = pvi_codegen::compile("tests/specs/six_dof.toml")?;
/// assert_eq!((summary.name.as_str(), summary.states, summary.inputs), ("six_dof", 12, 6));
/// assert!(out.join("six_dof.rs").exists());
/// // src/lib.rs: pvi_macros::include_solver!("six_dof");
/// # Ok::<(), pvi_codegen::Error>(())
/// ```
pub fn compile(spec: impl AsRef<Path>) -> Result<Summary, Error> {
    Builder::new().compile(spec)
}

/// Generate the solvers for several specs into `OUT_DIR`, one module each
/// (from `build.rs`); the summaries in the specs' order.
///
/// **Arguments**: `specs`, spec paths relative to the crate's manifest directory.
pub fn compile_all<P: AsRef<Path>>(specs: &[P]) -> Result<Vec<Summary>, Error> {
    Builder::new().compile_all(specs)
}

/// Options of the `build.rs` front end.
///
/// ```
/// let out = std::env::temp_dir().join(format!("pvi-doc-builder-{}", std::process::id()));
/// std::fs::create_dir_all(&out).unwrap();
/// let summaries = pvi_codegen::Builder::new()
///     .out_dir(&out)
///     .emit_rerun_if_changed(false)
///     .compile_all(&["tests/specs/six_dof.toml", "tests/specs/long_varying.toml"])?;
/// assert_eq!(summaries.len(), 2);
/// for s in &summaries {
///     assert!(out.join(format!("{}.rs", s.name)).exists());
/// }
/// // a bad spec is an error naming its key and line, not a panic
/// let bad = out.join("bad.toml");
/// std::fs::write(&bad, "name = \"bad\"\nhorizon = 0\nstates = 1\ninputs = 1\n[cost]\nstate = [1]\ninput = [1]\n").unwrap();
/// let e = pvi_codegen::Builder::new().out_dir(&out).compile(&bad).unwrap_err();
/// assert!(e.to_string().contains("line 2: `horizon`: must be at least 1"), "{e}");
/// # Ok::<(), pvi_codegen::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Builder {
    out_dir: Option<PathBuf>,
    emit_rerun: bool,
}

impl Default for Builder {
    /// The same as [`Builder::new`].
    fn default() -> Self {
        Builder::new()
    }
}

impl Builder {
    /// Modules go to `$OUT_DIR`, and cargo is told to rerun on each spec.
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

impl Builder {
    /// [`Builder::compile`] for each spec, in order; the first error stops it.
    pub fn compile_all<P: AsRef<Path>>(&self, specs: &[P]) -> Result<Vec<Summary>, Error> {
        specs.iter().map(|spec| self.compile(spec)).collect()
    }
}

/// Leaves the file's timestamp alone when nothing changed, so dependants do not rebuild.
pub fn write_if_changed(path: &Path, contents: &str) -> Result<(), Error> {
    if std::fs::read_to_string(path).ok().as_deref() == Some(contents) {
        return Ok(());
    }
    std::fs::write(path, contents).map_err(|e| Error::Io(path.to_owned(), e))
}
