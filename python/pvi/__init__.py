"""The PVI toolchain from Python.

- ``pvi.solvers.<name>.Solver()``: each solver of the generated crate
  (panda_pvi, panda_one_step, di2d, panda_pvi_soft, panda_pvi_rate,
  panda_pvi_rate_soft, panda_pvi_rate4, panda_pvi_rate4_soft); ``solve(params)`` takes a dict of numpy arrays
  named as the Rust ``Params`` fields.
- ``pvi.Panda(locked=...)``: the Panda model (M, C, G, J, flange pose).
- ``pvi.Controller(scenario)``: the Panda controller of a scenario, as
  ``pvi simulate`` runs it.
"""

from types import SimpleNamespace

import numpy as np

from . import _pvi

__all__ = ["solvers", "Solver", "Result", "Panda", "Controller"]


class Result:
    """One solve: ``u``, ``x``, ``y`` (and the bound and rate multipliers)
    as numpy arrays, ``objective``, ``status`` (the Rust variant's name:
    "Solved", "MaxIterations", "Infeasible", "InvalidInput") and
    ``iterations``."""

    def __init__(self, status, iterations, objective, arrays):
        self.status = status
        self.iterations = iterations
        self.objective = objective
        for name, shape, values in arrays:
            setattr(self, name, np.array(values, dtype=np.float64).reshape(shape))

    def __repr__(self):
        return f"Result(status={self.status!r}, iterations={self.iterations}, objective={self.objective!r})"


class Solver:
    """A generated solver by module name; ``solve(params)`` never raises
    for non-finite values (status "InvalidInput"), and raises ValueError,
    naming the field, for a wrong shape or an unknown field."""

    def __init__(self, name):
        self._native = _pvi.NativeSolver(name)
        self.name = name
        self.shapes = {field: tuple(shape) for field, shape in self._native.shapes()}

    @property
    def settings(self):
        """{"max_iterations": ..., "tolerance": ...} of the next solve (the spec's until set)."""
        max_iterations, tolerance = self._native.settings()
        return {"max_iterations": max_iterations, "tolerance": tolerance}

    def set_settings(self, max_iterations=None, tolerance=None):
        """Sets either setting (the other kept); ValueError, naming it, for
        a value out of range, and the settings stay as they were."""
        current = self.settings
        max_iterations = current["max_iterations"] if max_iterations is None else max_iterations
        if not isinstance(max_iterations, int) or isinstance(max_iterations, bool) or not 0 <= max_iterations < 2**32:
            raise ValueError(f"max_iterations must be an integer between 1 and 1000, found {max_iterations!r}")
        try:
            tolerance = current["tolerance"] if tolerance is None else float(tolerance)
        except (TypeError, ValueError):
            raise ValueError(f"tolerance must be a number in (0, 1), found {tolerance!r}") from None
        self._native.set_settings(max_iterations, tolerance)

    def solve(self, params, warm=None):
        """Solves; with ``warm`` (stages, 0 or more) the finish first tries
        the last solve's active set shifted by that many stages."""
        if warm is not None and (not isinstance(warm, int) or isinstance(warm, bool) or warm < 0):
            raise ValueError(f"warm must be a number of stages (an integer >= 0), found {warm!r}")
        fields = []
        for field, value in params.items():
            if field not in self.shapes:
                raise ValueError(f"{self.name}: unknown field `{field}` (Params has {', '.join(self.shapes)})")
            array = np.asarray(value, dtype=np.float64)
            if array.shape != self.shapes[field]:
                raise ValueError(
                    f"{self.name}: field `{field}` has shape {array.shape}, expected {self.shapes[field]}"
                )
            fields.append((field, array.ravel().tolist()))
        return Result(*self._native.solve(fields, warm))


def _solver_class(name):
    return type("Solver", (Solver,), {"__init__": lambda self: Solver.__init__(self, name)})


solvers = SimpleNamespace(**{name: SimpleNamespace(Solver=_solver_class(name)) for name in _pvi.SOLVERS})


class Panda:
    """The Panda model (panda.toml): 7 joints, or 6 with joint 7 locked."""

    def __init__(self, locked=False):
        self._native = _pvi.NativePanda(bool(locked))
        self.dof = self._native.dof()

    def evaluate(self, q, qd=None):
        """{M, C, G, J, position, rotation} at (q, qd) as numpy arrays."""
        q = np.asarray(q, dtype=np.float64).ravel()
        qd = np.zeros(self.dof) if qd is None else np.asarray(qd, dtype=np.float64).ravel()
        out = self._native.evaluate(q.tolist(), qd.tolist())
        return {k: np.array(v, dtype=np.float64).reshape(shape) for k, (shape, v) in out.items()}

    def mass_matrix(self, q):
        return self.evaluate(q)["M"]

    def gravity(self, q):
        return self.evaluate(q)["G"]

    def jacobian(self, q):
        return self.evaluate(q)["J"]


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise ValueError(f"cannot write {v!r} into a scenario")


def _toml(d):
    """A scenario dict as TOML text (tables and arrays of tables as the files have them)."""
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v, True))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v, many in tables:
        for item in (v if many else [v]):
            lines.append(f"[[{k}]]" if many else f"[{k}]")
            lines.extend(f"{kk} = {_toml_value(vv)}" for kk, vv in item.items())
    return "\n".join(lines) + "\n"


class Controller:
    """The Panda controller of a scenario (a built-in name, a TOML file, or
    a dict of its keys): ``step(t, q, qd, f_ext) -> tau`` (6 joints, gravity
    included), ``last()`` what the tick did (status, faults, F_mod, h)."""

    def __init__(self, scenario):
        text = _toml(scenario) if isinstance(scenario, dict) else str(scenario)
        self._native = _pvi.NativeController(text)
        self.start = np.array(self._native.start())

    def step(self, t, q, qd, f_ext):
        return np.array(
            self._native.step(
                float(t),
                np.asarray(q, dtype=np.float64).ravel().tolist(),
                np.asarray(qd, dtype=np.float64).ravel().tolist(),
                np.asarray(f_ext, dtype=np.float64).ravel().tolist(),
            )
        )

    def last(self):
        return self._native.last()


class Session:
    """One run of a Panda scenario with the plant outside (MuJoCo's, say):
    ``tick(k, q, qd)`` reads the plant's state with the scenario's sensor
    noise and faults, runs the controller and the robot interface, logs the
    period, and returns (the joint torques the arm receives, the true push
    on the flange). ``obstacles=False`` is the nominal twin the metrics
    compare against. ``write_run`` writes what ``pvi simulate`` writes."""

    def __init__(self, scenario, obstacles=True):
        text = _toml(scenario) if isinstance(scenario, dict) else str(scenario)
        self._native = _pvi.NativeSession(text, bool(obstacles))
        self.start = np.array(self._native.start())
        self.steps = self._native.steps()
        self.period = self._native.period()

    def tick(self, k, q, qd):
        tau, force = self._native.tick(
            int(k),
            np.asarray(q, dtype=np.float64).ravel().tolist(),
            np.asarray(qd, dtype=np.float64).ravel().tolist(),
        )
        return np.array(tau), np.array(force)


def write_run(controlled, nominal, out, extra=None):
    """log.csv, metrics.json (with ``extra``'s keys) and the figures of a
    controlled run and its nominal twin into ``out``; the metrics as a dict."""
    import json

    text = _pvi.write_run(controlled._native, nominal._native, str(out), json.dumps(extra or {}))
    return json.loads(text)


__all__ += ["Session", "write_run"]
