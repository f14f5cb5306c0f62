"""Builds the objects of an nmm model file in CasADi SX and generates C for them.

The model semantics follow docs/model-format.md (car_like base, planar arm, planar_position
task, custom expressions); the derivation mirrors the paper's objects, written with CasADi's
own jacobian/gradient so that CasADi does its own CSE and simplification.

usage: python3 casadi_model.py MODEL.json OUTDIR
writes OUTDIR/casadi_<name>.c (functions casadi_* taking the parameters as an input, and
casadi_folded_* with them folded in) and OUTDIR/casadi_<name>_ops.json (op counts).
"""
import json
import sys
from pathlib import Path

import casadi as ca

FUNCS = {"sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "sqrt": ca.sqrt, "exp": ca.exp, "ln": ca.log,
         "abs": ca.fabs, "atan2": ca.atan2}


def expr(value, names):
    if isinstance(value, (int, float)):
        return ca.SX(value)
    return eval(value.replace("^", "**"), {"__builtins__": {}}, {**FUNCS, **names})


def build(model, folded, prefix):
    """The functions; with `folded` the parameters are numbers in the code, otherwise an input
    vector p (as nmm's generated functions take them)."""
    params = model.get("parameters", {})
    p = ca.SX.sym("p", len(params))
    names = {k: (ca.SX(v) if folded else p[i]) for i, (k, v) in enumerate(params.items())}
    arm, base, task = model["arm"], model["base"], model["task"]
    qm = [j["name"] for j in arm["joints"]]
    if base["kind"] == "car_like":
        pose = base.get("pose", ["x", "y", "theta"])
        steer = [base.get("steering", "phi")]
    else:
        pose, steer = base["pose"], base["steering"]
    config = qm + pose + steer
    q = ca.SX.sym("q", len(config))
    names.update({n: q[i] for i, n in enumerate(config)})
    nm, npose, nphi = len(qm), len(pose), len(steer)
    qm_s, p_s, phi_s = q[:nm], q[nm:nm + npose], q[nm + npose:]

    if base["kind"] == "car_like":
        ell = expr(base["wheelbase"], names)
        th, ph = names[pose[2]], names[steer[0]]
        if base["drive"] == "front":
            gp = ca.vertcat(ca.cos(th) * ca.cos(ph), ca.sin(th) * ca.cos(ph), ca.sin(ph) / ell)
        else:
            gp = ca.vertcat(ca.cos(th), ca.sin(th), ca.tan(ph) / ell)
        frame = (names[pose[0]], names[pose[1]], th)
    else:
        cols = [ca.vertcat(*[expr(e, names) for e in col]) for col in base["gp_columns"]]
        gp = ca.horzcat(*cols)
        frame = tuple(expr(e, names) for e in base["frame"]) if "frame" in base else None

    if task["kind"] == "planar_position":
        mx, my = [expr(v, names) for v in arm.get("mount", [0, 0])]
        angle = expr(arm.get("mount_angle", 0), names)
        px, py = mx, my
        for j in arm["joints"]:
            angle = angle + names[j["name"]]
            ln = expr(j["length"], names)
            px, py = px + ln * ca.cos(angle), py + ln * ca.sin(angle)
        x, y, th = frame
        f = ca.vertcat(x + ca.cos(th) * px - ca.sin(th) * py, y + ca.sin(th) * px + ca.cos(th) * py)
    else:
        f = ca.vertcat(*[expr(o["expr"], names) for o in task["outputs"]])

    mp = gp.shape[1]
    um = ca.SX.sym("u_m", nm)
    up = ca.SX.sym("u_p", mp)
    jm = ca.jacobian(f, qm_s)
    jp = ca.jacobian(f, p_s)
    jbar = ca.horzcat(jm, ca.mtimes(jp, gp))
    dgp = ca.horzcat(*[ca.jacobian(ca.vec(gp), phi_s[j]) for j in range(nphi)])
    v = ca.mtimes(jbar, ca.vertcat(um, up))
    a_phi = ca.jacobian(v, phi_s)
    a = ca.horzcat(jbar, a_phi)
    drift = ca.vertcat(um, ca.mtimes(gp, up), ca.SX.zeros(nphi))
    b = ca.jtimes(v, q, drift)
    h = ca.sqrt(ca.det(ca.mtimes(jbar, jbar.T)))
    grad_h = ca.gradient(h, q)

    # One step of law (10)+(11) with a plain pseudoinverse: (u̇_m, u̇_p, u_φ).
    nt = f.shape[0]
    td, tdd, tddd = ca.SX.sym("t_d", nt), ca.SX.sym("t_d_dot", nt), ca.SX.sym("t_d_ddot", nt)
    kp, kd, dm, dpp = ca.SX.sym("kp", nt), ca.SX.sym("kd", nt), ca.SX.sym("dm", nm), ca.SX.sym("dp", mp)
    e = td - f
    ed = tdd - v
    r = tddd + kd * ed + kp * e - b
    ainv = ca.mtimes(a.T, ca.inv(ca.mtimes(a, a.T)))
    z = ca.vertcat(-dm * um, -dpp * up, ca.SX.zeros(nphi))
    step = ca.mtimes(ainv, r) + z - ca.mtimes(ainv, ca.mtimes(a, z))

    # One step of law (8) with a plain pseudoinverse and a constant step size α:
    # (ū, u_φ) = (J̄†(ṫ_d + F e) + α (w̄ − J̄†J̄ w̄), α ∇_φ H), w̄ = (∇_m H, G_pᵀ ∇_p H).
    # Inputs in law (10)'s positions: F where F_P is, α where D_p is.
    gain, alpha = ca.SX.sym("f_gain", nt), ca.SX.sym("alpha")
    jinv = ca.mtimes(jbar.T, ca.inv(ca.mtimes(jbar, jbar.T)))
    wbar = ca.vertcat(grad_h[:nm], ca.mtimes(gp.T, grad_h[nm:nm + npose]))
    ubar = ca.mtimes(jinv, tdd + gain * e) + alpha * (wbar - ca.mtimes(jinv, ca.mtimes(jbar, wbar)))
    law8 = ca.vertcat(ubar, alpha * grad_h[nm + npose:])

    # Every function takes (q, u_m, u_p, p) so that one calling convention serves all.
    ins = [q, um, up, p]
    fns = [
        ca.Function(prefix + "f", ins, [f]),
        ca.Function(prefix + "jbar", ins, [jbar]),
        ca.Function(prefix + "gp", ins, [gp]),
        ca.Function(prefix + "dgp_dphi", ins, [dgp]),
        ca.Function(prefix + "a", ins, [a]),
        ca.Function(prefix + "b", ins, [b]),
        ca.Function(prefix + "h", ins, [h]),
        ca.Function(prefix + "grad_h", ins, [grad_h]),
        ca.Function(prefix + "acceleration_terms", ins, [f, jm, ca.mtimes(jp, gp), a_phi, b]),
        ca.Function(prefix + "law10_step", ins + [td, tdd, tddd, kp, kd, dm, dpp], [step]),
        ca.Function(prefix + "law8_step", ins + [td, tdd, tddd, gain, kd, dm, alpha], [law8]),
    ]
    return fns


NOT_OPS = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}


def op_count(fn):
    """Every instruction that computes: +, −, ×, ÷, unary minus, squares, and each math call."""
    return sum(1 for k in range(fn.n_instructions()) if fn.instruction_id(k) not in NOT_OPS)


def main():
    model_file, out = Path(sys.argv[1]), Path(sys.argv[2])
    model = json.loads(model_file.read_text())
    out.mkdir(parents=True, exist_ok=True)
    gen = ca.CodeGenerator(f"casadi_{model['name']}.c", {"with_header": True})
    ops = {}
    for folded, prefix in [(False, "casadi_"), (True, "casadi_folded_")]:
        for fn in build(model, folded, prefix):
            gen.add(fn)
            ops[fn.name()] = op_count(fn)
    gen.generate(str(out) + "/")
    (out / f"casadi_{model['name']}_ops.json").write_text(json.dumps(ops, indent=1))
    print(json.dumps(ops))


if __name__ == "__main__":
    main()
