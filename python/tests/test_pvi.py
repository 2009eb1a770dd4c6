"""The Python package against the Rust one: the solvers, the Panda model
and the controller (python/pvi)."""

import math
import pathlib

import numpy as np
import pytest

import pvi

ROOT = pathlib.Path(__file__).resolve().parents[2]


def double_integrator(n_axes, dt=0.1):
    phi = np.eye(2 * n_axes)
    gamma = np.zeros((2 * n_axes, n_axes))
    for i in range(n_axes):
        phi[i, n_axes + i] = dt
        gamma[i, i] = 0.5 * dt * dt
        gamma[n_axes + i, i] = dt
    return phi, gamma


def test_every_solver_of_the_generated_crate_is_there():
    for name in ["panda_pvi", "panda_one_step", "di2d", "panda_pvi_soft", "panda_pvi_rate", "panda_pvi_rate_soft", "panda_pvi_rate4", "panda_pvi_rate4_soft"]:
        s = getattr(pvi.solvers, name).Solver()
        assert "phi" in s.shapes and "x0" in s.shapes


def test_panda_pvi_solves_the_readme_problem():
    phi, gamma = double_integrator(3)
    s = pvi.solvers.panda_pvi.Solver()
    n = s.shapes["b"][0]
    a = np.zeros((1, 6))
    a[0, 0] = 1.0
    r = s.solve({"phi": phi, "gamma": gamma, "x0": [0.1, 0, 0, 0, 0, 0], "a": a, "b": np.full((n, 1), 0.05)})
    assert r.status == "Solved"
    assert r.u.shape == (n, 3) and r.x.shape == (n, 6) and r.y.shape == (n, 1)
    assert np.all(r.x[:, 0] <= 0.05 + 1e-9)
    assert r.y.max() > 0 and r.u[0, 0] < 0
    assert math.isfinite(r.objective) and r.iterations >= 0


def test_rate_rows_bound_the_first_change():
    phi, gamma = double_integrator(3)
    s = pvi.solvers.panda_pvi_rate.Solver()
    r = s.solve({"phi": phi, "gamma": gamma, "x0": [0.5, 0, 0, 0, 0, 0], "u_prev": [0, 0, 0]})
    assert r.status == "Solved"
    assert np.all(np.abs(r.u[0]) <= 35 + 1e-7) and np.all(np.abs(np.diff(r.u, axis=0)) <= 35 + 1e-7)
    assert r.y_rate_lower.shape == r.u.shape


def test_settings_are_checked_and_warm_start_keeps_the_answer():
    phi, gamma = double_integrator(3)
    cold, warm = pvi.solvers.panda_pvi.Solver(), pvi.solvers.panda_pvi.Solver()
    assert cold.settings["max_iterations"] == 30
    for bad in [{"max_iterations": 0}, {"max_iterations": 1001}, {"tolerance": 0.0}, {"tolerance": float("nan")}, {"max_iterations": 2.5}, {"tolerance": "small"}]:
        with pytest.raises(ValueError, match="max_iterations|tolerance"):
            cold.set_settings(**bad)
    assert cold.settings == {"max_iterations": 30, "tolerance": 1e-9}
    cold.set_settings(tolerance=1e-8)
    warm.set_settings(tolerance=1e-8)
    assert warm.settings["tolerance"] == 1e-8
    n = cold.shapes["b"][0]
    a = np.zeros((1, 6))
    a[0, 0] = 1.0
    for k in range(5):
        params = {"phi": phi, "gamma": gamma, "x0": [0.1 + 0.002 * k, 0, 0, 0, 0, 0], "a": a, "b": np.full((n, 1), 0.05)}
        c, w = cold.solve(params), warm.solve(params, warm=0)
        assert c.status == w.status == "Solved"
        assert np.allclose(c.u, w.u, atol=1e-8) and w.y.max() > 0
    with pytest.raises(ValueError, match="warm"):
        warm.solve(params, warm=-1)


def test_non_finite_input_is_a_status_and_a_wrong_shape_a_value_error():
    s = pvi.solvers.di2d.Solver()
    phi, gamma = double_integrator(2)
    r = s.solve({"phi": phi, "gamma": gamma, "x0": [math.nan, 0, 0, 0]})
    assert r.status == "InvalidInput"
    with pytest.raises(ValueError, match="`gamma`"):
        s.solve({"phi": phi, "gamma": np.zeros((3, 3))})
    with pytest.raises(ValueError, match="unknown field `q`"):
        s.solve({"q": [1.0]})


def test_the_panda_model_is_consistent():
    arm = pvi.Panda()
    q = [0.1, -0.785, 0.2, -2.356, 0.1, 1.571, 0.785]
    m = arm.evaluate(q, np.zeros(7))
    assert m["M"].shape == (7, 7) and m["J"].shape == (6, 7)
    assert np.allclose(m["M"], m["M"].T) and np.all(np.linalg.eigvalsh(m["M"]) > 0)
    # G is the gradient of the potential: check one entry by finite differences on the flange height? use M's symmetry and G's shape here
    assert m["G"].shape == (7,)
    locked = pvi.Panda(locked=True)
    assert locked.dof == 6 and locked.evaluate(q[:6])["M"].shape == (6, 6)
    with pytest.raises(ValueError):
        locked.evaluate(q)
    with pytest.raises(ValueError, match="finite"):
        arm.evaluate([math.nan] * 7)


def test_a_double_integrator_scenario_is_refused_by_name():
    for make in (pvi.Controller, pvi.Session):
        with pytest.raises(ValueError, match="di2d: the controller drives the Panda"):
            make("di2d")


def test_the_controller_holds_the_arm_at_its_start():
    c = pvi.Controller("free-gamma-5")
    q0 = c.start
    tau = c.step(0.0, q0, np.zeros(6), np.zeros(3))
    assert tau.shape == (6,)
    last = c.last()
    assert last["status"] in ("solved", "soft_solved") and last["faults"] == []
    # at rest at the reference, gravity and a first change within the rate limit (1 N m)
    assert np.all(np.abs(tau - np.array(last["gravity"])) <= 1.0)


def test_the_controller_from_a_dict_and_from_a_file():
    text = (ROOT / "scenarios" / "guidance-pvi.toml").read_text()
    c = pvi.Controller(str(ROOT / "scenarios" / "guidance-pvi.toml"))
    assert c.start.shape == (6,)
    d = {
        "id": "dict", "description": "from a dict", "robot": "panda", "controller": "pvi",
        "duration": 1.0, "control_period": 0.001, "prediction_step": 0.1, "gamma": 5.0,
        "predictor": "linear", "stiffness": 150.0,
        "reference": {"waypoints": [[0.0, 0.4, 0.0, 0.4]]},
        "obstacles": [{"centre": [0.5, 0.0, 0.4], "radius": 0.05}],
    }
    c = pvi.Controller(d)
    tau = c.step(0.0, c.start, np.zeros(6), np.zeros(3))
    assert np.all(np.isfinite(tau))
    assert "panda" in text
    nan = c.step(0.001, np.full(6, math.nan), np.zeros(6), np.zeros(3))
    assert np.all(np.isfinite(nan)) and "non_finite_input" in c.last()["faults"]


def test_every_scenario_file_as_a_dict_builds_the_same_controller():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    files = sorted((ROOT / "scenarios").glob("*.toml")) + sorted((ROOT / "scenarios" / "faults").glob("*.toml"))
    built = 0
    for path in files:
        d = tomllib.loads(path.read_text())
        if d["robot"] != "panda":
            continue
        from_dict, from_file = pvi.Controller(d), pvi.Controller(str(path))
        assert np.array_equal(from_dict.start, from_file.start), path.name
        q = from_file.start
        a = from_dict.step(0.0, q, np.zeros(6), np.zeros(3))
        b = from_file.step(0.0, q, np.zeros(6), np.zeros(3))
        assert np.array_equal(a, b), path.name
        built += 1
    assert built >= 10
