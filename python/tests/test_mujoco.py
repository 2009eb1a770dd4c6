"""The controller on an independent plant: MuJoCo (examples/mujoco/run.py),
free-gamma-5 and guidance-pvi, the safety distance and the joints' limits held."""

import importlib.util
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("mujoco_run", ROOT / "examples" / "mujoco" / "run.py")
runner = importlib.util.module_from_spec(spec)
spec.loader.exec_module(runner)


def check(scenario, tmp_path, *flags):
    out = tmp_path / scenario
    m = runner.main([scenario, "--out", str(out), *flags])
    written = json.loads((out / "metrics.json").read_text())
    assert written["plant"] == "mujoco" and written["d_min"] == m["d_min"]
    for name in ["log.csv", "path.svg", "h.svg"]:
        assert (out / name).exists(), name
    # the same keys as pvi simulate's metrics.json
    for key in ["d_min", "violations", "mae_position", "t_dur", "min_h", "final_error", "tau_rate_max", "rate_limited_ticks"]:
        assert key in written, key
    # MuJoCo's joints within the velocity limits and ranges where libfranka stops the robot
    assert written["joint_velocity_ratio_max"] <= 1.0, written
    assert written["joint_position_excess_max"] == 0.0, written
    return written


def test_free_gamma_5_keeps_the_safety_distance_under_mujoco(tmp_path):
    m = check("free-gamma-5", tmp_path)
    assert m["violations"] == 0 and m["d_min"] >= 0.05 - 1e-3, m
    assert m["min_h"] >= -1e-6 and m["final_error"] < 0.01, m
    assert m["tau_rate_max"] <= 1000 and m["rate_limited_ticks"] == 0, m


def test_guidance_pvi_keeps_the_safety_distance_under_mujoco(tmp_path):
    m = check("guidance-pvi", tmp_path)
    assert m["violations"] == 0 and m["d_min"] >= 0.05 - 1e-3, m
    assert m["tau_rate_max"] <= 1000 and m["rate_limited_ticks"] == 0, m


def test_guidance_pvi_holds_with_menagerie_joint_armature_and_damping(tmp_path):
    # a mismatch the controller's model does not have; it broke D_s
    # before the model-error estimate (docs/python.md)
    m = check("guidance-pvi", tmp_path, "--menagerie-joints")
    assert m["menagerie_joints"] is True
    assert m["violations"] == 0 and m["d_min"] >= 0.05 - 1e-3, m


def test_free_gamma_5_holds_with_menagerie_joint_armature_and_damping(tmp_path):
    # a mismatch the controller's model does not have
    m = check("free-gamma-5", tmp_path, "--menagerie-joints")
    assert m["menagerie_joints"] is True
    assert m["violations"] == 0 and m["d_min"] >= 0.05 - 1e-3, m
