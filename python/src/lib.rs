//! `pvi._pvi`: the native half of the Python package `pvi` (python/pvi/):
//! the generated solvers, the Panda model and the controller. Arrays cross
//! as flat lists of floats with their shapes; the Python half turns them
//! into numpy arrays and checks the shapes, naming the field.

use nalgebra::{SVector, Vector3};
use pvi::qp::{
    PandaOneStepGainsQp, PandaOneStepQp, PandaPviRate4SafeQp, PandaPviRateSafeQp, PandaPviSafeQp,
};
use pvi::robot::PandaController;
use pvi::sim::run::panda_controller;
use pvi::sim::run::PandaSolver;
use pvi::sim::scenario::Robot;
use pvi::sim::session::PandaSession;
use pvi::sim::Scenario;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A field: its name and shape.
type Shape = (String, Vec<usize>);
/// An array: its name, shape and flat (row-major) values.
type Array = (String, Vec<usize>, Vec<f64>);

/// One generated module behind a common face.
trait AnySolver: Send + Sync {
    fn params_shapes(&self) -> Vec<Shape>;
    /// Solves cold, or warm with the last active set shifted by `warm` stages.
    fn solve(&mut self, fields: &[(String, Vec<f64>)], warm: Option<usize>) -> Outcome;
    /// (max_iterations, tolerance) of the next solve.
    fn settings(&self) -> (u32, f64);
    /// Sets them, or the generated module's message for the refused one.
    fn set_settings(&mut self, max_iterations: u32, tolerance: f64) -> Result<(), String>;
}

/// A solve's result: status name, iterations, objective, arrays.
struct Outcome {
    status: &'static str,
    iterations: u32,
    objective: f64,
    arrays: Vec<Array>,
}

macro_rules! solver {
    ($ty:ident, $($m:ident)::+) => {
        struct $ty(Box<$($m)::+::Solver>, Box<$($m)::+::Params>);
        impl $ty {
            fn new() -> Self {
                $ty(Box::new($($m)::+::Solver::new()), Box::default())
            }
        }
        impl AnySolver for $ty {
            fn params_shapes(&self) -> Vec<Shape> {
                use $($m)::+ as m;
                let staged = |per_stage: bool, rest: &[usize]| -> Vec<usize> {
                    let mut s = if per_stage { vec![m::N] } else { Vec::new() };
                    s.extend_from_slice(rest);
                    s
                };
                let mut out = vec![
                    ("phi".to_owned(), staged(m::TIME_VARYING, &[m::NX, m::NX])),
                    ("gamma".to_owned(), staged(m::TIME_VARYING, &[m::NX, m::NU])),
                ];
                if m::AFFINE {
                    out.push(("c".to_owned(), vec![m::N, m::NX]));
                }
                out.push(("x0".to_owned(), vec![m::NX]));
                out.push(("x_ref".to_owned(), vec![m::N, m::NX]));
                out.push(("u_ref".to_owned(), vec![m::N, m::NU]));
                if m::NC > 0 {
                    out.push(("a".to_owned(), staged(m::PER_STAGE_CONSTRAINTS, &[m::NC, m::NX])));
                    out.push(("b".to_owned(), vec![m::N, m::NC]));
                }
                if m::INPUT_RATE.is_some() {
                    out.push(("u_prev".to_owned(), vec![m::NU]));
                }
                out
            }
            fn settings(&self) -> (u32, f64) {
                let s = self.0.settings();
                (s.max_iterations, s.tolerance)
            }
            fn set_settings(&mut self, max_iterations: u32, tolerance: f64) -> Result<(), String> {
                use $($m)::+ as m;
                self.0.set_settings(m::Settings { max_iterations, tolerance }).map_err(|e| e.to_string())
            }
            fn solve(&mut self, fields: &[(String, Vec<f64>)], warm: Option<usize>) -> Outcome {
                use $($m)::+ as m;
                let p = &mut *self.1;
                *p = m::Params::default();
                for (name, v) in fields {
                    let mut it = v.iter().copied();
                    let mut fill = |dst: &mut [f64]| dst.iter_mut().for_each(|d| *d = it.next().unwrap_or(0.0));
                    let stages = |per: bool| if per { m::N } else { 1 };
                    match name.as_str() {
                        "phi" => (0..stages(m::TIME_VARYING)).for_each(|k| p.stage_phi_mut(k).iter_mut().for_each(|r| fill(r))),
                        "gamma" => (0..stages(m::TIME_VARYING)).for_each(|k| p.stage_gamma_mut(k).iter_mut().for_each(|r| fill(r))),
                        "c" => (0..m::N).for_each(|k| if let Some(c) = p.stage_offset_mut(k) { fill(c) }),
                        "x0" => fill(&mut p.x0),
                        "x_ref" => p.x_ref.iter_mut().for_each(|r| fill(r)),
                        "u_ref" => p.u_ref.iter_mut().for_each(|r| fill(r)),
                        "a" => (0..stages(m::PER_STAGE_CONSTRAINTS)).for_each(|k| if let Some(a) = p.stage_constraint_mut(k) { a.iter_mut().for_each(|r| fill(r)) }),
                        "b" => (0..m::N).for_each(|k| if let Some(b) = p.stage_rhs_mut(k) { fill(b) }),
                        "u_prev" => if let Some(u) = p.previous_input_mut() { fill(u) },
                        _ => {}
                    }
                }
                let s = match warm {
                    Some(stages) => self.0.solve_warm_shifted(&self.1, stages),
                    None => self.0.solve(&self.1),
                };
                let flat = |rows: &[[f64; m::NU]]| rows.iter().flatten().copied().collect::<Vec<f64>>();
                let mut arrays = vec![
                    ("u".to_owned(), vec![m::N, m::NU], flat(&s.u)),
                    ("x".to_owned(), vec![m::N, m::NX], s.x.iter().flatten().copied().collect()),
                    ("y".to_owned(), vec![m::N, m::NC], s.y.iter().flatten().copied().collect()),
                    ("y_lower".to_owned(), vec![m::N, m::NU], flat(&s.y_lower)),
                    ("y_upper".to_owned(), vec![m::N, m::NU], flat(&s.y_upper)),
                ];
                if let Some((lower, upper)) = s.rate_multipliers() {
                    arrays.push(("y_rate_lower".to_owned(), vec![m::N, m::NU], flat(lower)));
                    arrays.push(("y_rate_upper".to_owned(), vec![m::N, m::NU], flat(upper)));
                }
                Outcome {
                    status: match s.info.status {
                        m::Status::Solved => "Solved",
                        m::Status::MaxIterations => "MaxIterations",
                        m::Status::Infeasible => "Infeasible",
                        m::Status::InvalidInput => "InvalidInput",
                    },
                    iterations: s.info.iterations,
                    objective: s.objective,
                    arrays,
                }
            }
        }
    };
}

solver!(PandaPvi, pvi_generated::panda_pvi);
solver!(PandaOneStep, pvi_generated::panda_one_step);
solver!(Di2d, pvi_generated::di2d);
solver!(PandaPviSoft, pvi_generated::panda_pvi_soft);
solver!(PandaPviRate, pvi_generated::panda_pvi_rate);
solver!(PandaPviRateSoft, pvi_generated::panda_pvi_rate_soft);
solver!(PandaPviRate4, pvi_generated::panda_pvi_rate4);
solver!(PandaPviRate4Soft, pvi_generated::panda_pvi_rate4_soft);

/// The generated crate's solvers, by module name.
const SOLVERS: [&str; 8] = [
    "panda_pvi",
    "panda_one_step",
    "di2d",
    "panda_pvi_soft",
    "panda_pvi_rate",
    "panda_pvi_rate_soft",
    "panda_pvi_rate4",
    "panda_pvi_rate4_soft",
];

fn make_solver(name: &str) -> Option<Box<dyn AnySolver>> {
    Some(match name {
        "panda_pvi" => Box::new(PandaPvi::new()),
        "panda_one_step" => Box::new(PandaOneStep::new()),
        "di2d" => Box::new(Di2d::new()),
        "panda_pvi_soft" => Box::new(PandaPviSoft::new()),
        "panda_pvi_rate" => Box::new(PandaPviRate::new()),
        "panda_pvi_rate_soft" => Box::new(PandaPviRateSoft::new()),
        "panda_pvi_rate4" => Box::new(PandaPviRate4::new()),
        "panda_pvi_rate4_soft" => Box::new(PandaPviRate4Soft::new()),
        _ => return None,
    })
}

/// A generated solver: `shapes()` of its parameters, `solve(fields)`.
#[pyclass(module = "pvi._pvi")]
struct NativeSolver {
    inner: Box<dyn AnySolver>,
}

#[pymethods]
impl NativeSolver {
    #[new]
    fn new(name: &str) -> PyResult<Self> {
        make_solver(name)
            .map(|inner| NativeSolver { inner })
            .ok_or_else(|| {
                PyKeyError::new_err(format!("no solver `{name}` (have: {})", SOLVERS.join(", ")))
            })
    }

    /// [(field, shape)] of `Params`, in its order.
    fn shapes(&self) -> Vec<Shape> {
        self.inner.params_shapes()
    }

    /// Solves with the given fields (flat, row-major; missing ones zero),
    /// warm when `warm` gives the stages to shift the last active set by:
    /// (status, iterations, objective, [(name, shape, flat values)]).
    #[pyo3(signature = (fields, warm=None))]
    fn solve(
        &mut self,
        fields: Vec<(String, Vec<f64>)>,
        warm: Option<usize>,
    ) -> (String, u32, f64, Vec<Array>) {
        let o = self.inner.solve(&fields, warm);
        (o.status.to_owned(), o.iterations, o.objective, o.arrays)
    }

    /// (max_iterations, tolerance) of the next solve.
    fn settings(&self) -> (u32, f64) {
        self.inner.settings()
    }

    /// Sets the iteration bound and the tolerance; ValueError, naming the
    /// setting, for a value out of range (the settings stay as they were).
    fn set_settings(&mut self, max_iterations: u32, tolerance: f64) -> PyResult<()> {
        self.inner
            .set_settings(max_iterations, tolerance)
            .map_err(pyo3::exceptions::PyValueError::new_err)
    }
}

/// The Panda model at (q, qd): mass matrix, Coriolis matrix, gravity,
/// Jacobian (base frame, flange), flange position and rotation.
#[pyclass(module = "pvi._pvi")]
struct NativePanda {
    locked: bool,
}

fn flat<const R: usize, const C: usize>(
    m: &nalgebra::SMatrix<f64, R, C>,
) -> (Vec<usize>, Vec<f64>) {
    // row-major, as numpy reads it
    (
        vec![R, C],
        (0..R)
            .flat_map(|r| (0..C).map(move |c| m[(r, c)]))
            .collect(),
    )
}

#[pymethods]
impl NativePanda {
    #[new]
    fn new(locked: bool) -> Self {
        NativePanda { locked }
    }

    /// Joints the model drives: 6 locked, 7 otherwise.
    fn dof(&self) -> usize {
        if self.locked {
            6
        } else {
            7
        }
    }

    /// {name: (shape, flat values)} at (q, qd).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
        qd: Vec<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let n = self.dof();
        if q.len() != n || qd.len() != n {
            return Err(PyValueError::new_err(format!(
                "q and qd need {n} entries, found {} and {}",
                q.len(),
                qd.len()
            )));
        }
        if !q.iter().chain(&qd).all(|v| v.is_finite()) {
            return Err(PyValueError::new_err("q and qd must be finite"));
        }
        macro_rules! put {
            ($s:expr) => {{
                let s = $s;
                d.set_item("M", flat(&s.mass_matrix))?;
                d.set_item("C", flat(&s.coriolis_matrix))?;
                d.set_item(
                    "G",
                    (vec![n], s.gravity.iter().copied().collect::<Vec<f64>>()),
                )?;
                d.set_item("J", flat(&s.jacobian))?;
                d.set_item(
                    "position",
                    (vec![3], s.position.iter().copied().collect::<Vec<f64>>()),
                )?;
                d.set_item("rotation", flat(&s.rotation))?;
            }};
        }
        if self.locked {
            let (q, qd) = (
                SVector::<f64, 6>::from_column_slice(&q),
                SVector::<f64, 6>::from_column_slice(&qd),
            );
            put!(pvi::panda::Panda::locked().evaluate(&q, &qd));
        } else {
            let (q, qd) = (
                SVector::<f64, 7>::from_column_slice(&q),
                SVector::<f64, 7>::from_column_slice(&qd),
            );
            put!(pvi::panda::Panda::full().evaluate(&q, &qd));
        }
        Ok(d)
    }
}

/// The scenario's controller, with the solver the simulator gives it.
enum AnyController {
    Pvi(PandaController<PandaPviRateSafeQp>),
    Pvi4(PandaController<PandaPviRate4SafeQp>),
    PviPaper(PandaController<PandaPviSafeQp>),
    OneStep(PandaController<PandaOneStepQp>),
    OneStepGains(PandaController<PandaOneStepGainsQp>),
}

/// The Panda controller of a scenario (`pvi simulate`'s): `step(t, q, qd,
/// f_ext)` gives the joint torques and what the tick did.
#[pyclass(module = "pvi._pvi", unsendable)]
struct NativeController {
    inner: AnyController,
    start: Vec<f64>,
    tick: Option<pvi::robot::PandaTick>,
}

/// The package builds the N = 10 controllers only; `pvi simulate` has the others.
fn other_horizon() -> PyErr {
    PyValueError::new_err("horizon: the Python package runs the PVI controller at N = 10 only; `pvi simulate` and `pvi sweep` run the others")
}

fn build(s: &Scenario) -> PyResult<(AnyController, Vec<f64>)> {
    let err = |e: pvi::sim::SimError| PyValueError::new_err(e.to_string());
    Ok(match PandaSolver::of(s) {
        PandaSolver::PviRate => {
            let (c, q0) = panda_controller::<PandaPviRateSafeQp>(s, true).map_err(err)?;
            (AnyController::Pvi(c), q0.iter().copied().collect())
        }
        PandaSolver::PviRate4 => {
            let (c, q0) = panda_controller::<PandaPviRate4SafeQp>(s, true).map_err(err)?;
            (AnyController::Pvi4(c), q0.iter().copied().collect())
        }
        PandaSolver::Pvi => {
            let (c, q0) = panda_controller::<PandaPviSafeQp>(s, true).map_err(err)?;
            (AnyController::PviPaper(c), q0.iter().copied().collect())
        }
        PandaSolver::OneStep => {
            let (c, q0) = panda_controller::<PandaOneStepQp>(s, true).map_err(err)?;
            (AnyController::OneStep(c), q0.iter().copied().collect())
        }
        PandaSolver::OneStepGains => {
            let (c, q0) = panda_controller::<PandaOneStepGainsQp>(s, true).map_err(err)?;
            (AnyController::OneStepGains(c), q0.iter().copied().collect())
        }
        PandaSolver::PviRateAt(_) => return Err(other_horizon()),
    })
}

#[pymethods]
impl NativeController {
    /// From a scenario: a built-in name, a file, or its TOML text.
    #[new]
    fn new(scenario: &str) -> PyResult<Self> {
        let s = scenario_of(scenario)?;
        let (inner, start) = build(&s)?;
        Ok(NativeController {
            inner,
            start,
            tick: None,
        })
    }

    /// The start pose q0 (6 joints, joint 7 locked): the flange at the
    /// reference's first waypoint.
    fn start(&self) -> Vec<f64> {
        self.start.clone()
    }

    /// One period: joint torques (6, gravity included) at time t.
    fn step(&mut self, t: f64, q: Vec<f64>, qd: Vec<f64>, f_ext: Vec<f64>) -> PyResult<Vec<f64>> {
        if q.len() != 6 || qd.len() != 6 || f_ext.len() != 3 {
            return Err(PyValueError::new_err(format!(
                "step needs q and qd of 6 joints and f_ext of 3, found {}, {} and {}",
                q.len(),
                qd.len(),
                f_ext.len()
            )));
        }
        let (q, qd, f) = (
            SVector::<f64, 6>::from_column_slice(&q),
            SVector::<f64, 6>::from_column_slice(&qd),
            Vector3::from_column_slice(&f_ext),
        );
        let tick = match &mut self.inner {
            AnyController::Pvi(c) => c.step(t, &q, &qd, &f),
            AnyController::Pvi4(c) => c.step(t, &q, &qd, &f),
            AnyController::PviPaper(c) => c.step(t, &q, &qd, &f),
            AnyController::OneStep(c) => c.step(t, &q, &qd, &f),
            AnyController::OneStepGains(c) => c.step(t, &q, &qd, &f),
        };
        self.tick = Some(tick);
        Ok(tick.tau.iter().copied().collect())
    }

    /// What the last tick did: status, faults, F_mod, h, gravity, position.
    fn last<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(t) = &self.tick {
            let faults: Vec<&str> = pvi::controller::Faults::ALL
                .iter()
                .filter(|(f, _)| t.record.faults.contains(*f))
                .map(|(_, n)| *n)
                .collect();
            d.set_item("status", t.record.status.name())?;
            d.set_item("iterations", t.record.iterations)?;
            d.set_item("faults", PyList::new(py, faults)?)?;
            d.set_item(
                "f_mod",
                t.record.f_mod.iter().copied().collect::<Vec<f64>>(),
            )?;
            d.set_item("h", t.record.h)?;
            d.set_item("gravity", t.gravity.iter().copied().collect::<Vec<f64>>())?;
            d.set_item("position", t.position.iter().copied().collect::<Vec<f64>>())?;
            d.set_item("force", t.force.iter().copied().collect::<Vec<f64>>())?;
        }
        Ok(d)
    }
}

/// A run with an outside plant (`pvi::sim::session::PandaSession`) behind one face.
trait AnySession {
    fn steps(&self) -> usize;
    fn tick(
        &mut self,
        k: usize,
        q: &SVector<f64, 6>,
        qd: &SVector<f64, 6>,
    ) -> (SVector<f64, 6>, Vector3<f64>);
    fn finish(self: Box<Self>) -> pvi::sim::RunResult;
}

impl<S: pvi::qp::MpcQp> AnySession for PandaSession<S> {
    fn steps(&self) -> usize {
        PandaSession::steps(self)
    }
    fn tick(
        &mut self,
        k: usize,
        q: &SVector<f64, 6>,
        qd: &SVector<f64, 6>,
    ) -> (SVector<f64, 6>, Vector3<f64>) {
        PandaSession::tick(self, k, q, qd)
    }
    fn finish(self: Box<Self>) -> pvi::sim::RunResult {
        PandaSession::finish(*self, pvi::sim::Pace::Free)
    }
}

/// A Panda scenario from a built-in name, a file, or its TOML text.
fn scenario_of(text: &str) -> PyResult<Scenario> {
    let s = if text.contains('\n') {
        Scenario::parse(text, "<scenario>")
    } else {
        Scenario::load(text)
    }
    .map_err(|e| PyValueError::new_err(e.to_string()))?;
    if s.robot != Robot::Panda {
        return Err(PyValueError::new_err(format!(
            "{}: the controller drives the Panda; this scenario's robot is the double integrator",
            s.id
        )));
    }
    Ok(s)
}

/// One run of a scenario with the plant outside (MuJoCo's): `tick(k, q,
/// qd)` reads the plant's state with the scenario's sensor noise and
/// faults, runs the controller and the robot interface, logs the period,
/// and gives the torques the arm receives and the true push on the flange.
#[pyclass(module = "pvi._pvi", unsendable)]
struct NativeSession {
    inner: Option<Box<dyn AnySession>>,
    scenario: Scenario,
    start: Vec<f64>,
}

#[pymethods]
impl NativeSession {
    #[new]
    fn new(scenario: &str, obstacles: bool) -> PyResult<Self> {
        let s = scenario_of(scenario)?;
        let err = |e: pvi::sim::SimError| PyValueError::new_err(e.to_string());
        let (inner, q0): (Box<dyn AnySession>, SVector<f64, 6>) = match PandaSolver::of(&s) {
            PandaSolver::PviRate => {
                let (x, q0) =
                    PandaSession::<PandaPviRateSafeQp>::new(&s, obstacles).map_err(err)?;
                (Box::new(x), q0)
            }
            PandaSolver::PviRate4 => {
                let (x, q0) =
                    PandaSession::<PandaPviRate4SafeQp>::new(&s, obstacles).map_err(err)?;
                (Box::new(x), q0)
            }
            PandaSolver::Pvi => {
                let (x, q0) = PandaSession::<PandaPviSafeQp>::new(&s, obstacles).map_err(err)?;
                (Box::new(x), q0)
            }
            PandaSolver::OneStep => {
                let (x, q0) = PandaSession::<PandaOneStepQp>::new(&s, obstacles).map_err(err)?;
                (Box::new(x), q0)
            }
            PandaSolver::OneStepGains => {
                let (x, q0) =
                    PandaSession::<PandaOneStepGainsQp>::new(&s, obstacles).map_err(err)?;
                (Box::new(x), q0)
            }
            PandaSolver::PviRateAt(_) => return Err(other_horizon()),
        };
        Ok(NativeSession {
            inner: Some(inner),
            start: q0.iter().copied().collect(),
            scenario: s,
        })
    }

    fn start(&self) -> Vec<f64> {
        self.start.clone()
    }

    fn steps(&self) -> usize {
        self.inner.as_ref().map_or(0, |i| i.steps())
    }

    fn period(&self) -> f64 {
        self.scenario.control_period
    }

    fn tick(&mut self, k: usize, q: Vec<f64>, qd: Vec<f64>) -> PyResult<(Vec<f64>, Vec<f64>)> {
        let inner = self
            .inner
            .as_mut()
            .ok_or_else(|| PyValueError::new_err("the run is written already"))?;
        if q.len() != 6 || qd.len() != 6 {
            return Err(PyValueError::new_err(
                "tick needs q and qd of the 6 driven joints",
            ));
        }
        let (tau, f) = inner.tick(
            k,
            &SVector::from_column_slice(&q),
            &SVector::from_column_slice(&qd),
        );
        Ok((tau.iter().copied().collect(), f.iter().copied().collect()))
    }
}

/// Writes the controlled run beside its nominal twin into `out` as `pvi
/// simulate` does (log.csv, metrics.json with `extra`'s keys added, the
/// figures); returns metrics.json's text.
#[pyfunction]
fn write_run(
    controlled: &mut NativeSession,
    nominal: &mut NativeSession,
    out: &str,
    extra: &str,
) -> PyResult<String> {
    let taken = |s: &mut NativeSession| {
        s.inner
            .take()
            .ok_or_else(|| PyValueError::new_err("the run is written already"))
    };
    let mut r = taken(controlled)?.finish();
    let n = taken(nominal)?.finish();
    for (a, b) in r.samples.iter_mut().zip(&n.samples) {
        a.nominal = b.position;
    }
    let extra: serde_json::Value =
        serde_json::from_str(extra).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let dir = std::path::Path::new(out);
    pvi::sim::report::write(dir, &controlled.scenario, &r, Some(extra))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    std::fs::read_to_string(dir.join("metrics.json"))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The module.
#[pymodule]
fn _pvi(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SOLVERS", SOLVERS.to_vec())?;
    m.add_class::<NativeSolver>()?;
    m.add_class::<NativePanda>()?;
    m.add_class::<NativeController>()?;
    m.add_class::<NativeSession>()?;
    m.add_function(wrap_pyfunction!(write_run, m)?)?;
    Ok(())
}
