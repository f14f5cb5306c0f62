#!/usr/bin/env python3
"""Reference forward kinematics and Jacobians of every URDF model, computed with Pinocchio.

For each model file in models/ whose arm is `"kind": "urdf"`, this builds the URDF with
Pinocchio (pip packages `pin`), draws random arm and base configurations, and writes
tests/urdf/<model>.json: the end effector's world position and rotation and its 6 x n_m
Jacobian (linear velocity of the end effector, then angular velocity, both in world axes)
at each configuration. tests/urdf_pinocchio.rs compares nmm's generated functions with them.

Nothing here uses nmm: the model file only says which URDF, which links, and where the chain
sits on the base (mount, mount_rpy, tool, tool_rpy); the base pose (x, y, theta) places the
base frame on the ground, turned about the vertical.

    python3 -m venv /tmp/pin && /tmp/pin/bin/pip install pin==4.1.0
    /tmp/pin/bin/python tests/urdf/reference.py          # all URDF models
    /tmp/pin/bin/python tests/urdf/reference.py panda_car # one
"""

import json
import math
import pathlib
import sys

import numpy as np
import pinocchio as pin

SAMPLES = 200
ROOT = pathlib.Path(__file__).resolve().parents[2]


def value(v, params):
    """A number of the model file: a number, or an expression over its parameters."""
    if isinstance(v, (int, float)):
        return float(v)
    return float(eval(v, {"__builtins__": {}, "pi": math.pi, **params}))


def rpy_matrix(rpy):
    return pin.rpy.rpyToMatrix(*rpy)


def transform(xyz, rpy):
    return pin.SE3(rpy_matrix(rpy), np.array(xyz, dtype=float))


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def reference(model_file):
    spec = json.loads(model_file.read_text())
    arm = spec["arm"]
    params = {k: float(v) for k, v in spec.get("parameters", {}).items()}
    triple = lambda key: [value(v, params) for v in arm.get(key, [0, 0, 0])]
    mount = transform(triple("mount"), triple("mount_rpy"))
    tool = transform(triple("tool"), triple("tool_rpy"))
    urdf = model_file.parent / arm["urdf"]

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    root = model.getFrameId(arm["root"])
    tip = model.getFrameId(arm["tip"])
    assert root < len(model.frames) and tip < len(model.frames), "root or tip not found"
    above_root = set(model.supports[model.frames[root].parentJoint])
    chain = [j for j in model.supports[model.frames[tip].parentJoint] if j not in above_root]
    names = [model.names[j] for j in chain]

    rng = np.random.default_rng(20261215)
    samples = []
    while len(samples) < SAMPLES:
        q = pin.neutral(model)
        arm_q = []
        for j in chain:
            lo, hi = model.lowerPositionLimit[model.idx_qs[j]], model.upperPositionLimit[model.idx_qs[j]]
            if not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo > 2 * math.pi:
                lo, hi = -math.pi, math.pi
            x = rng.uniform(lo, hi)
            arm_q.append(x)
            if model.nqs[j] == 2:  # continuous joint: (cos, sin)
                q[model.idx_qs[j]], q[model.idx_qs[j] + 1] = math.cos(x), math.sin(x)
            else:
                q[model.idx_qs[j]] = x
        base = [rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-math.pi, math.pi)]

        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        o_root, o_tip = data.oMf[root], data.oMf[tip]
        jac = pin.getFrameJacobian(model, data, tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        columns = [model.idx_vs[j] for j in chain]
        r_root = o_root.rotation.T
        lin, ang = r_root @ jac[:3, columns], r_root @ jac[3:, columns]

        c, s = math.cos(base[2]), math.sin(base[2])
        world_base = pin.SE3(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), np.array([base[0], base[1], 0.0]))
        world_root = world_base * mount
        world_tip = world_root * o_root.inverse() * o_tip
        world_ee = world_tip * tool
        r = world_root.rotation
        offset = world_tip.rotation @ tool.translation
        j_lin = r @ lin - skew(offset) @ (r @ ang)
        j_ang = r @ ang

        # The Z-Y-X angles of the task are smooth only away from pitch = +-pi/2.
        rot = world_ee.rotation
        if math.hypot(rot[0, 0], rot[1, 0]) < 0.2:
            continue
        samples.append(
            {
                "arm": arm_q,
                "base": base,
                "position": world_ee.translation.tolist(),
                "rotation": rot.reshape(-1).tolist(),
                "jacobian": np.vstack([j_lin, j_ang]).tolist(),
            }
        )
    return {
        "model": spec["name"],
        "urdf": str(urdf.relative_to(ROOT)),
        "joints": names,
        "generator": f"tests/urdf/reference.py with Pinocchio {pin.__version__}",
        "samples": samples,
    }


def main():
    wanted = set(sys.argv[1:])
    for model_file in sorted((ROOT / "models").glob("*.json")):
        spec = json.loads(model_file.read_text())
        if spec.get("arm", {}).get("kind") != "urdf" or (wanted and spec["name"] not in wanted):
            continue
        out = ROOT / "tests" / "urdf" / f"{spec['name']}.json"
        out.write_text(json.dumps(reference(model_file), indent=None) + "\n")
        print(f"{out.relative_to(ROOT)}: {SAMPLES} configurations")


if __name__ == "__main__":
    main()
