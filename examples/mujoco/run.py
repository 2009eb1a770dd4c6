"""A PVI scenario with MuJoCo as the plant.

    python examples/mujoco/run.py SCENARIO --out DIR [--menagerie-joints] [--integrator euler|rk4]

SCENARIO is a built-in name or a TOML file, as for ``pvi simulate``. The
Panda is MuJoCo's model of the example-robot-data URDF (pip
``example-robot-data``, the source of data/panda.toml): meshes stripped,
the hand and fingers removed (the controller's model is the bare arm to the
flange), joint 7 fixed at the controller's locked angle. MuJoCo integrates
at the 1 kHz control period. The controller, the sensor noise and faults,
and the robot interface come from the Python package ``pvi``
(``pvi.Session``), so DIR gets what ``pvi simulate`` writes: log.csv,
metrics.json (same keys, plus ``plant``) and the figures.

``--menagerie-joints`` adds MuJoCo Menagerie's joint armature
(0.1 kg m^2) and damping (1 N m s/rad), which the controller's model does
not have: a model mismatch.
"""

import argparse
import math
import pathlib
import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

import pvi

LOCKED_ANGLE = math.pi / 2  # data/panda.toml [locked] value
ARM_LINKS = [f"panda_link{i}" for i in range(9)]


def urdf_path():
    """The URDF in example-robot-data's install prefix (found through the
    distribution's file list: importing the package is not needed)."""
    from importlib import metadata

    dist = metadata.distribution("example-robot-data")
    for f in dist.files or []:
        if str(f).endswith("robots/panda_description/urdf/panda.urdf"):
            return pathlib.Path(dist.locate_file(f))
    sys.exit("error: example-robot-data has no panda.urdf (pip install example-robot-data)")


def rpy_matrix(rpy):
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def matrix_rpy(m):
    pitch = math.asin(-max(-1.0, min(1.0, m[2, 0])))
    roll = math.atan2(m[2, 1], m[2, 2])
    yaw = math.atan2(m[1, 0], m[0, 0])
    return roll, pitch, yaw


def arm_urdf(text):
    """The bare arm: no meshes, no hand, joint 7 fixed at LOCKED_ANGLE."""
    root = ET.fromstring(text)
    for link in root.findall("link"):
        if link.get("name") not in ARM_LINKS:
            root.remove(link)
            continue
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
    for joint in root.findall("joint"):
        if joint.find("child").get("link") not in ARM_LINKS:
            root.remove(joint)
        elif joint.get("name") == "panda_joint7":
            origin = joint.find("origin")
            rpy = [float(v) for v in origin.get("rpy").split()]
            theta = LOCKED_ANGLE
            rz = np.array([[math.cos(theta), -math.sin(theta), 0], [math.sin(theta), math.cos(theta), 0], [0, 0, 1]])
            origin.set("rpy", " ".join(repr(v) for v in matrix_rpy(rpy_matrix(rpy) @ rz)))
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "safety_controller", "dynamics"):
                for e in joint.findall(tag):
                    joint.remove(e)
    # the link8 placeholder has no mass: MuJoCo fuses it into link7 (fixed joint)
    return ET.tostring(root, encoding="unicode")


def load_model(menagerie_joints, integrator):
    model = mujoco.MjModel.from_xml_string(arm_urdf(urdf_path().read_text()))
    assert model.nv == 6, f"expected the 6 driven joints, MuJoCo built {model.nv}"
    model.opt.timestep = 1e-3
    model.opt.integrator = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "rk4": mujoco.mjtIntegrator.mjINT_RK4}[integrator]
    # the rigid-body model of data/panda.toml: no joint friction or damping
    # unless asked for (the URDF's own dynamics tags are not the arm's)
    model.dof_damping[:] = 1.0 if menagerie_joints else 0.0
    model.dof_armature[:] = 0.1 if menagerie_joints else 0.0
    model.dof_frictionloss[:] = 0.0
    return model


def run(scenario, obstacles, model):
    session = pvi.Session(scenario, obstacles=obstacles)
    data = mujoco.MjData(model)
    data.qpos[:] = session.start
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    arm = pvi.Panda(locked=True)
    for k in range(session.steps):
        tau, push = session.tick(k, data.qpos.copy(), data.qvel.copy())
        if not np.all(np.isfinite(data.qpos)):
            sys.exit(f"error: MuJoCo's state became non-finite at t = {k * session.period:.3f} s")
        # the push on the flange as joint torques, through the model's Jacobian
        jacobian = arm.evaluate(data.qpos, data.qvel)["J"]
        data.qfrc_applied[:] = tau + jacobian[:3].T @ push
        mujoco.mj_step(model, data)
    return session


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="a built-in scenario name or a TOML file")
    parser.add_argument("--out", required=True, help="directory for log.csv, metrics.json and figures")
    parser.add_argument("--menagerie-joints", action="store_true", help="Menagerie's joint armature and damping")
    parser.add_argument("--integrator", choices=["euler", "rk4"], default="euler")
    args = parser.parse_args(argv)
    model = load_model(args.menagerie_joints, args.integrator)
    controlled = run(args.scenario, True, model)
    nominal = run(args.scenario, False, model)
    extra = {
        "plant": "mujoco",
        "mujoco_version": mujoco.__version__,
        "integrator": args.integrator,
        "menagerie_joints": args.menagerie_joints,
    }
    m = pvi.write_run(controlled, nominal, args.out, extra)
    print(
        f"{m['id']} under MuJoCo: d_min {m['d_min']:.4f} m, violations {m['violations']}, "
        f"mae_position {m['mae_position']:.4f} m, final_error {m['final_error']:.4f} m, "
        f"tau_rate_max {m['tau_rate_max']:.0f} N m/s; wrote {args.out}"
    )
    return m


if __name__ == "__main__":
    main()
