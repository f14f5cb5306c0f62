"""nmm from Python, timed: the cost of one call and the throughput of a batch of 10,000, against
a loop of single calls and against what a Python user would pick instead (CasADi's
Function.map(N) and SymPy's lambdify to vectorised NumPy, where they are installed).

    python python/bench.py            # needs the package installed (pip install ./python)

Times are medians of repeated runs (timeit), in the process's own thread, on whatever machine
runs it; every competitor's output is converted to a NumPy array of nmm's shape and checked
against nmm's values, so that the same work is timed.
"""

import json
import sys
import timeit
from pathlib import Path

import numpy as np

import nmm

ROOT = Path(__file__).resolve().parents[1]
N = 10_000


def median_time(fn, number, repeat=7):
    return float(np.median(timeit.repeat(fn, number=number, repeat=repeat))) / number


def fmt(seconds):
    if seconds < 1e-6:
        return f"{seconds * 1e9:.0f} ns"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.2f} µs"
    return f"{seconds * 1e3:.2f} ms"


def casadi_car(model_file):
    """car_2r's f and J_m in CasADi SX, built by bench/compare's model builder (parameters folded)."""
    import casadi as ca

    sys.path.insert(0, str(ROOT / "bench" / "compare"))
    import casadi_model

    model = json.loads(Path(model_file).read_text())
    fns = {f.name(): f for f in casadi_model.build(model, True, "")}
    q = ca.SX.sym("q", fns["f"].size1_in(0))
    f = fns["f"](q, 0, 0, 0)
    nm = len(model["arm"]["joints"])
    out = {"f": ca.Function("f", [q], [f]), "jm": ca.Function("jm", [q], [ca.jacobian(f, q[:nm])])}
    return out


def sympy_car(model_file):
    """car_2r's f and J_m in SymPy, lambdified to vectorised NumPy."""
    import sympy as sp

    model = json.loads(Path(model_file).read_text())
    params = {k: sp.Float(v) for k, v in model.get("parameters", {}).items()}
    arm, base = model["arm"], model["base"]
    qm = [j["name"] for j in arm["joints"]]
    pose = base.get("pose", ["x", "y", "theta"])
    steer = [base.get("steering", "phi")]
    syms = {n: sp.Symbol(n) for n in qm + pose + steer}
    env = {**params, **syms, "sin": sp.sin, "cos": sp.cos}

    def expr(v):
        return sp.sympify(v, locals=env) if isinstance(v, str) else sp.Float(v)

    mx, my = [expr(v) for v in arm.get("mount", [0, 0])]
    angle, px, py = expr(arm.get("mount_angle", 0)), mx, my
    for j in arm["joints"]:
        angle = angle + syms[j["name"]]
        px, py = px + expr(j["length"]) * sp.cos(angle), py + expr(j["length"]) * sp.sin(angle)
    x, y, th = (syms[n] for n in pose)
    f = sp.Matrix([x + sp.cos(th) * px - sp.sin(th) * py, y + sp.sin(th) * px + sp.cos(th) * py])
    jm = f.jacobian([syms[n] for n in qm])
    args = [syms[n] for n in qm + pose + steer]
    return {"f": sp.lambdify(args, f, "numpy"), "jm": sp.lambdify(args, jm, "numpy")}


def main():
    rows = []
    for name in ["car_2r", "panda_car"]:
        m = nmm.Model.builtin(name)
        rng = np.random.default_rng(1)
        Q = rng.uniform(-1, 1, (N, m.nq))
        q = Q[0]
        for fn in ["f", "jm", "h", "grad_h"]:
            call = getattr(m, fn)
            single = median_time(lambda: call(q), 20_000)
            batch = median_time(lambda: call(Q), 20)
            loop = median_time(lambda: [call(x) for x in Q], 3)
            rows.append([name, fn, "nmm", fmt(single), fmt(batch), fmt(batch / N), fmt(loop)])
        if name == "car_2r":
            for label, build, run in [
                ("CasADi map(N)", casadi_car, lambda fns, fn: (lambda x: fns[fn].map(N)(x.T))),
                ("SymPy lambdify", sympy_car, lambda fns, fn: (lambda x: fns[fn](*x.T))),
            ]:
                try:
                    fns = build(ROOT / "models" / f"{name}.json")
                except ImportError as e:
                    rows.append([name, "-", label, f"not installed ({e.name})", "", "", ""])
                    continue
                for fn in ["f", "jm"]:
                    batched = run(fns, fn)
                    shape = (N,) + getattr(m, fn)(q).shape

                    def as_numpy(x, fn=fn, batched=batched):
                        out = np.asarray(batched(x), dtype=float)
                        if label.startswith("CasADi"):
                            # map(N) returns the N results side by side: (nt, N·cols).
                            cols = shape[2] if len(shape) == 3 else 1
                            return out.reshape(out.shape[0], N, cols).transpose(1, 0, 2).reshape(shape)
                        return np.moveaxis(np.broadcast_to(out, out.shape[:-1] + (N,)), -1, 0).reshape(shape)

                    np.testing.assert_allclose(as_numpy(Q), getattr(m, fn)(Q), rtol=1e-12, atol=1e-12)
                    one = fns[fn]
                    single = median_time(lambda: np.asarray(one(q) if label.startswith("CasADi") else one(*q), dtype=float), 5_000)
                    batch = median_time(lambda: as_numpy(Q), 20)
                    rows.append([name, fn, label, fmt(single), fmt(batch), fmt(batch / N), ""])
    head = ["model", "function", "with", "one call", f"batch of {N:,}", "per point", "loop of single calls"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
