"""Reference values for the Panda model from Pinocchio, an independent
rigid-body implementation, on the same URDF (example-robot-data 6.0.0).

The hand and fingers are removed from the URDF so that the model is the arm
up to the massless flange panda_link8, as in data/panda.toml. Writes
tests/data/panda_reference.json, which tests/panda_model.rs compares against.

    pip install pin==4.1.0 example-robot-data==6.0.0
    python3 tools/panda_reference.py
"""
import hashlib
import json
import os
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

EXPECTED_SHA256 = "63792d2679f22c4e41cda2c4d9d903644e628970ad0656b9eec8485113941555"
HAND = {"panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_hand_tcp"}


def arm_urdf():
    import site
    candidates = [os.path.join(d, "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf")
                  for d in site.getsitepackages()]
    path = next(c for c in candidates if os.path.exists(c))
    data = open(path, "rb").read()
    assert hashlib.sha256(data).hexdigest() == EXPECTED_SHA256, "unexpected URDF"
    root = ET.fromstring(data)
    for el in list(root):
        if el.tag == "link" and el.get("name") in HAND:
            root.remove(el)
        if el.tag == "joint" and el.find("child").get("link") in HAND:
            root.remove(el)
    return ET.tostring(root, encoding="unicode")


def main():
    model = pin.buildModelFromXML(arm_urdf())
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    assert model.nq == 7, model.nq
    locked_value = np.pi / 2
    q_lock = pin.neutral(model)
    q_lock[6] = locked_value
    locked = pin.buildReducedModel(model, [model.getJointId("panda_joint7")], q_lock)
    rng = np.random.default_rng(7)
    cases = []
    configs = [np.zeros(7), np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])]
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    for _ in range(6):
        configs.append(lower + (upper - lower) * rng.uniform(0.1, 0.9, 7))
    for q in configs:
        for name, m, qa in (("full", model, q), ("locked", locked, q[:6])):
            n = m.nq
            qd = rng.normal(0, 1.0, n)
            qdd = rng.normal(0, 2.0, n)
            d = m.createData()
            fid = m.getFrameId("panda_link8")
            pin.forwardKinematics(m, d, qa, qd)
            pin.updateFramePlacements(m, d)
            pin.computeJointJacobians(m, d, qa)
            jac = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            pin.computeJointJacobiansTimeVariation(m, d, qa, qd)
            jdot = pin.getFrameJacobianTimeVariation(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            mass = pin.crba(m, d, qa)
            mass = np.triu(mass) + np.triu(mass, 1).T
            gravity = pin.computeGeneralizedGravity(m, d, qa)
            nle = pin.nonLinearEffects(m, d, qa, qd)
            tau = pin.rnea(m, d, qa, qd, qdd)
            place = d.oMf[fid]
            cases.append({
                "model": name,
                "q": list(map(float, q if name == "full" else q[:6])),
                "q7": float(locked_value if name == "locked" else q[6]),
                "qd": qd.tolist(), "qdd": qdd.tolist(),
                "position": place.translation.tolist(),
                "rotation": place.rotation.tolist(),
                "jacobian": jac.tolist(), "jacobian_dot": jdot.tolist(),
                "mass_matrix": mass.tolist(), "gravity": gravity.tolist(),
                "coriolis_vector": (nle - gravity).tolist(), "inverse_dynamics": tau.tolist(),
            })
    out = {"source": f"pinocchio {pin.__version__}, example-robot-data panda.urdf without hand", "cases": cases}
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "..", "tests", "data", "panda_reference.json"), "w") as f:
        json.dump(out, f, indent=1)
    print(f"wrote {len(cases)} cases")


if __name__ == "__main__":
    main()
