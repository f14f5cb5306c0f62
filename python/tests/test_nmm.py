"""The Python package against nmm itself: values, shapes, batching, errors, runs and laws."""

import csv
import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import nmm

ROOT = Path(__file__).resolve().parents[2]
FUNCTIONS = ["f", "jm", "jp", "gp", "jbar", "dgp_dphi", "h", "grad_h", "h_bounded", "grad_h_bounded"]
WITH_UP = ["a", "wheel_angles", "wheel_speeds"]


def cli():
    """The nmm binary; CI sets NMM_BIN, so there the comparisons cannot be skipped."""
    path = os.environ.get("NMM_BIN")
    if path:
        return path
    for build in ["release", "debug"]:
        candidate = ROOT / "target" / build / "nmm"
        if candidate.exists():
            return str(candidate)
    pytest.skip("no nmm binary (set NMM_BIN)")


def rng_points(m, n, seed=0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-3, 3, (n, m.nq)), rng.uniform(-1, 1, (n, m.nm)), rng.uniform(-1, 1, (n, m.mp)))


def call(m, name, q, u_m, u_p):
    if name in WITH_UP:
        return getattr(m, name)(q, u_p)
    if name == "b":
        return m.b(q, u_m, u_p)
    return getattr(m, name)(q)


def shape_of(m, name, wheels):
    return {
        "f": (m.nt,), "b": (m.nt,), "jm": (m.nt, m.nm), "jp": (m.nt, m.np), "gp": (m.np, m.mp),
        "jbar": (m.nt, m.nm + m.mp), "dgp_dphi": (m.nphi, m.np, m.mp), "a": (m.nt, m.nu),
        "h": (), "h_bounded": (), "grad_h": (m.nq,), "grad_h_bounded": (m.nq,),
        "wheel_angles": (wheels,), "wheel_speeds": (wheels,),
    }[name]


@pytest.mark.parametrize("name", nmm.Model.builtins())
def test_values_equal_the_generated_code_through_nmm_eval(name):
    m = nmm.Model.builtin(name)
    Q, UM, UP = rng_points(m, 10, seed=3)
    lines = "".join(json.dumps({"q": q.tolist(), "u_m": um.tolist(), "u_p": up.tolist()}) + "\n" for q, um, up in zip(Q, UM, UP))
    out = subprocess.run([cli(), "eval", name], input=lines, capture_output=True, text=True, check=True).stdout
    for (q, um, up), line in zip(zip(Q, UM, UP), out.splitlines()):
        ref = json.loads(line)
        for key in ["f", "jm", "jp", "gp", "jbar", "dgp_dphi", "a", "b", "grad_h", "wheel_angles", "wheel_speeds"]:
            want = np.array(ref[key], dtype=float).reshape(shape_of(m, key, len(ref["wheel_angles"])))
            got = call(m, key, q, um, up)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, err_msg=f"{name} {key}")
        assert abs(m.h(q) - ref["h"]) <= 1e-12 * max(1.0, abs(ref["h"]))


@pytest.mark.parametrize("name", nmm.Model.builtins())
def test_the_interpreter_gives_the_generated_numbers(name):
    g = nmm.Model.builtin(name)
    i = nmm.Model.load(ROOT / g.file)
    assert (i.name, i.configuration, i.inputs, i.task, i.params) == (g.name, g.configuration, g.inputs, g.task, g.params)
    assert g.generated and not i.generated
    Q, UM, UP = rng_points(g, 20, seed=4)
    for key in FUNCTIONS + WITH_UP + ["b"]:
        a, b = call(g, key, Q, UM, UP), call(i, key, Q, UM, UP)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12, err_msg=f"{name} {key}")


@pytest.mark.parametrize("name", ["car_2r", "cycab_3r", "justin_7dof", "panda_car"])
def test_shapes_and_a_batch_equals_the_loop(name):
    m = nmm.Model.builtin(name)
    Q, UM, UP = rng_points(m, 7, seed=5)
    wheels = len(m.wheel_angles(Q[0], UP[0]))
    for key in FUNCTIONS + WITH_UP + ["b"]:
        single = call(m, key, Q[0], UM[0], UP[0])
        assert np.shape(single) == shape_of(m, key, wheels), key
        batch = call(m, key, Q, UM, UP)
        assert batch.shape == (7,) + shape_of(m, key, wheels) and batch.dtype == np.float64, key
        loop = np.array([call(m, key, q, um, up) for q, um, up in zip(Q, UM, UP)])
        assert np.array_equal(batch, loop), key
    # Inputs shared by a batch broadcast.
    assert np.array_equal(m.b(Q, UM[0], UP[0]), np.array([m.b(q, UM[0], UP[0]) for q in Q]))
    for fused, args in [("velocity_terms", ()), ("gradient_terms", ()), ("bounded_gradient_terms", ()), ("acceleration_terms", (UM, UP))]:
        batch = getattr(m, fused)(Q, *args)
        for i in range(7):
            one = getattr(m, fused)(Q[i], *[a[i] for a in args])
            for field, value in one.items():
                assert np.array_equal(batch[field][i], value), (fused, field)
    terms = m.gradient_terms(Q[0])
    assert np.array_equal(terms["jm"], m.jm(Q[0]))
    assert abs(terms["h"] - m.h(Q[0])) <= 1e-12 * max(1.0, m.h(Q[0]))
    np.testing.assert_allclose(terms["grad_h"], m.grad_h(Q[0]), rtol=1e-12, atol=1e-12)


def test_attributes():
    m = nmm.Model.builtin("car_2r")
    assert (m.nq, m.nm, m.np, m.nphi, m.mp, m.nt, m.nu) == (6, 2, 3, 1, 1, 2, 4)
    assert m.configuration == ["theta1", "theta2", "x", "y", "theta", "phi"]
    assert m.task == ["x_ee", "y_ee"] and m.params == {"l": 0.7, "d": 0.4, "l1": 0.8, "l2": 0.5}
    assert m.rotation is None and nmm.Model.builtin("panda_car").rotation == 3
    assert "car_2r" in repr(m) and "car_2r" in nmm.Model.builtins()


def test_bad_input_raises_with_one_line():
    m = nmm.Model.builtin("car_2r")
    with pytest.raises(ValueError, match=r"`q` needs 6 numbers .* got shape \(5,\)"):
        m.f(np.zeros(5))
    with pytest.raises(ValueError, match=r"got shape \(2, 3, 6\)"):
        m.f(np.zeros((2, 3, 6)))
    with pytest.raises(ValueError, match=r"`q` has a non-finite value \(entry 2\)"):
        m.jm([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match=r"row 1, entry 0"):
        m.jm([[0] * 6, [np.inf] + [0] * 5])
    with pytest.raises(ValueError, match=r"`u_p` needs 1 numbers"):
        m.a(np.zeros(6), [1.0, 2.0])
    with pytest.raises(ValueError, match=r"`q` has 3 rows but `u_p` has 2"):
        m.a(np.zeros((3, 6)), np.zeros((2, 1)))
    with pytest.raises((TypeError, ValueError)):
        m.f(np.array(["a"] * 6))
    with pytest.raises(nmm.ModelError, match="unknown model `nope`"):
        nmm.Model.builtin("nope")
    bad = ROOT / "tests" / "bad_models" / "zero_wheelbase.json"
    expected = (ROOT / "tests" / "bad_models" / "zero_wheelbase.expected").read_text().strip()
    with pytest.raises(nmm.ModelError) as e:
        nmm.Model.load(bad)
    # The expected file names the model `models/bad.json`; the message after it is the same.
    assert str(e.value) == f"{bad}: " + expected.split(": ", 1)[1]
    with pytest.raises(nmm.ModelError, match="cannot read"):
        nmm.Model.load(ROOT / "no_such_model.json")


def test_hostile_arrays_do_not_crash_the_interpreter():
    m = nmm.Model.builtin("justin_7dof")
    empty = m.jm(np.zeros((0, m.nq)))
    assert empty.shape == (0, m.nt, m.nm)
    assert m.h(np.zeros((0, m.nq))).shape == (0,)
    assert m.wheel_angles(np.zeros((0, m.nq)), np.zeros(m.mp)).shape[0] == 0
    Q = np.random.default_rng(6).uniform(-1, 1, (10, m.nq))
    ref = m.jm(Q)
    assert np.array_equal(m.jm(np.asfortranarray(Q)), ref)
    wide = np.zeros((10, 2 * m.nq))
    wide[:, ::2] = Q
    assert np.array_equal(m.jm(wide[:, ::2]), ref)
    assert np.array_equal(m.jm(Q[::-1])[::-1], ref)
    assert np.array_equal(m.f(np.zeros(m.nq, dtype=np.int64)), m.f(np.zeros(m.nq)))
    assert np.array_equal(m.f(np.zeros(m.nq, dtype=np.float32)), m.f(np.zeros(m.nq)))
    assert np.array_equal(m.f([0] * m.nq), m.f(np.zeros(m.nq)))
    big = m.h(np.zeros((1_000_000, m.nq)))
    assert big.shape == (1_000_000,) and np.all(big == big[0])
    with pytest.raises(ValueError):
        m.f(np.zeros(()))
    with pytest.raises((TypeError, ValueError)):
        m.f(None)
    with pytest.raises((TypeError, ValueError)):
        m.f([[0.0] * m.nq, [0.0]])


def test_a_batch_releases_the_gil():
    m = nmm.Model.builtin("panda_car")
    Q = np.random.default_rng(7).uniform(-1, 1, (200_000, m.nq))
    started = threading.Event()
    result = {}

    def work():
        started.set()
        result["jm"] = m.jm(Q)

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    spins = 0
    while t.is_alive():
        spins += 1
    t.join()
    assert result["jm"].shape == (200_000, m.nt, m.nm)
    # Held, the GIL would stop this thread for the whole batch (a tenth of a second or more).
    assert spins > 10_000, spins


def read_log(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.mark.parametrize("scenario", ["paper_law10", "justin_7dof_law8_limits", "ur5_justin_cross"])
def test_a_run_equals_nmm_run(scenario, tmp_path):
    file = ROOT / "scenarios" / f"{scenario}.json"
    subprocess.run([cli(), "run", str(file), "--out", str(tmp_path)], capture_output=True, check=True, cwd=ROOT)
    run = nmm.run(file)
    want = json.loads((tmp_path / scenario / "summary.json").read_text())
    want["model"] = run.summary["model"]  # a name, or a path given the same way
    assert run.summary == want
    columns, rows = read_log(tmp_path / scenario / "log.csv")
    assert list(run.log) == columns
    for i, c in enumerate(columns):
        assert np.array_equal(run.log[c], rows[:, i], equal_nan=True), c


def test_a_scenario_as_a_dict_and_its_errors():
    spec = json.loads((ROOT / "scenarios" / "paper_law8.json").read_text())
    spec["duration"] = 2.0
    run = nmm.run(spec)
    assert run.log["t"].shape == (2001,) and run.log["t"][-1] == 2.0
    assert run.summary["law"] == "(8)"
    spec["law"]["alpha"] = -1
    with pytest.raises(nmm.ModelError, match=r"scenario: at `law\.alpha`: must be positive"):
        nmm.run(spec)
    with pytest.raises(nmm.ModelError, match="cannot read"):
        nmm.run(ROOT / "scenarios" / "missing.json")


def test_a_law_stepped_by_hand_gives_the_simulators_commands():
    file = ROOT / "scenarios" / "paper_law10.json"
    spec = json.loads(file.read_text())
    spec["duration"] = 3.0
    run = nmm.run(spec)
    m = nmm.Model.builtin("car_2r")
    law = nmm.Law.dynamic(m, kp=1.0, kd=2.0, dm=1.0, dp=1.0, filter={"kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2})
    # The scenario's line in its acceleration phase (0 < t ≤ 3 s < 11 s): s = a t²/2 with
    # a = L / (t_a (t_a + t_c)); at rest at t = 0.
    start, end = np.array([1.0, -1.0]), np.array([-2.0, 4.2])
    ta, tc = 11.0, 4.0
    length = np.linalg.norm(end - start)
    accel = length / (ta * (ta + tc))
    direction = (end - start) / length
    for k in range(len(run.log["t"])):
        t = run.log["t"][k]
        s, v, a = (0.5 * accel * t * t, accel * t, accel) if t > 0 else (0.0, 0.0, 0.0)
        q = np.array([run.log[c][k] for c in m.configuration])
        c = law.step(q, start + s * direction, v * direction, a * direction, dt=0.001)
        u = np.array([run.log[c_][k] for c_ in m.inputs])
        np.testing.assert_allclose(c.u, u, rtol=1e-9, atol=1e-12)
        assert not c.failed and c.u_phi.shape == (m.nphi,)
    with pytest.raises(ValueError, match="non-finite"):
        law.step([0, 0, np.inf, 0, 0, 0], [0, 0])
    with pytest.raises(ValueError, match="`t` needs 2 numbers"):
        law.step(np.zeros(6), [0.0])
    with pytest.raises(ValueError, match="one configuration at a time"):
        law.step(np.zeros((2, 6)), [0.0, 0.0])
    with pytest.raises(nmm.ModelError, match=r"law: at `law\.kp`"):
        nmm.Law.dynamic(m, kp=[1.0, 2.0, 3.0], kd=2.0)
    with pytest.raises(nmm.ModelError, match="law: at `limits`: unknown limits mode"):
        nmm.Law.pseudoinverse(m, gain=5.0, limits="sometimes")
    limited = nmm.Law.gradient(m, gain=5.0, alpha=0.5, limits="law")
    assert limited.step(np.zeros(6), [1.0, 1.0]).u.shape == (4,)


def test_check_runs_every_check():
    reports = nmm.Model.load(ROOT / "models" / "car_2r.json").check(points=30)
    assert [r["check"] for r in reports][:2] == ["J_m, J_p", "J̄"]
    assert all(r["skipped"] or all(e < 1e-6 for e in r["worst"].values()) for r in reports)
    skipped = [r for r in reports if r["skipped"]]
    assert [(r["check"], r["skipped"]) for r in skipped] == [("f32 vs f64", "the interpreter evaluates in f64 only")]


def test_the_paper_example_prints_the_case_study_table(tmp_path):
    example = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "paper.py")],
        capture_output=True, text=True, check=True,
    ).stdout.splitlines()
    table = subprocess.run([cli()], capture_output=True, text=True, check=True, cwd=tmp_path).stdout.splitlines()
    ours = {line.split()[0]: line.split()[1:5] for line in example[1:5]}
    theirs = {line.split()[0]: line.split()[1:4] for line in table[1:5]}
    assert list(ours) == ["paper_law5", "paper_law8", "paper_law8_alpha025", "paper_law10"] == list(theirs)
    for name, (law, rms, final, min_h) in ours.items():
        assert [law, rms, final] == theirs[name], name
        assert float(min_h) > 0


def test_the_guide_example_runs(monkeypatch, capsys):
    chapter = (ROOT / "docs" / "guide" / "python.md").read_text()
    code = chapter.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(ROOT)
    exec(compile(code, "docs/guide/python.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("[1.7 0. ] (2, 2) 1.3928") and out[1].startswith("0.2491")


def spatial_chain(n):
    """A spatial DH arm of `n` joints with a geometric pose task (σ_t = 6) on a car-like base:
    the chain `nmm scaling` measures (nmm_codegen::synthetic::spatial_chain)."""
    joints = [
        {"name": f"q{k}", "a": 0.05 if k % 3 == 0 else 0.1, "alpha": "pi/2" if k % 2 else "-pi/2",
         "d": 0.08 if k % 2 == 0 else 0.0, "theta": 0.1 * (k % 6)}
        for k in range(1, n + 1)
    ]
    return {"name": f"chain_{n}", "parameters": {"l": 0.7},
            "arm": {"kind": "dh", "mount": [0.3, 0, 0.4], "joints": joints},
            "base": {"kind": "car_like", "drive": "front", "wheelbase": "l"},
            "task": {"kind": "spatial_pose", "orientation": "geometric"}}


@pytest.mark.parametrize("n", [5, 9, 13])
def test_arms_of_any_size_run_and_step(n, tmp_path):
    # None of these dimensions is built in: the laws run on dynamically sized matrices.
    file = tmp_path / f"chain_{n}.json"
    file.write_text(json.dumps(spatial_chain(n)))
    m = nmm.Model.load(file)
    assert (m.nm, m.nt) == (n, 6)
    q0 = np.array([0.3] * n + [0.0, 0.0, 0.0, 0.1])
    point = m.f(q0) + np.array([0.05, 0.03, -0.02, 0.0, 0.0, 0.0])
    spec = {"name": f"chain_{n}", "model": str(file),
            "law": {"kind": "dynamic", "kp": 1.0, "kd": 2.0, "dm": 1.0, "dp": 1.0},
            "filter": {"kind": "filtering", "epsilon": 0.05, "lambda_max": 0.05},
            "trajectory": {"kind": "fixed", "point": point.tolist()}, "initial": q0.tolist(),
            "duration": 5.0, "step": 0.001}
    run = nmm.run(spec)
    scenario = tmp_path / f"chain_{n}_law10.json"
    scenario.write_text(json.dumps(spec))
    subprocess.run([cli(), "run", str(scenario), "--out", str(tmp_path / "out")], capture_output=True, check=True)
    assert run.summary == json.loads((tmp_path / "out" / f"chain_{n}" / "summary.json").read_text())
    # Law (10)+(11) with F_P = 1, F_D = 2 from rest: e(t) = e₀ (1 + t) exp(−t).
    e0 = np.linalg.norm([0.05, 0.03, -0.02])
    assert run.summary["failed_steps"] == 0
    assert abs(run.summary["pose_errors"]["final_position_m"] / (e0 * 6 * np.exp(-5)) - 1) < 0.01
    # The same law stepped by hand from the run's configurations gives the run's commands.
    law = nmm.Law.dynamic(m, kp=1.0, kd=2.0, dm=1.0, dp=1.0, filter=spec["filter"])
    zero = np.zeros(6)
    for k in range(200):
        q = np.array([run.log[c][k] for c in m.configuration])
        c = law.step(q, point, zero, zero, dt=0.001)
        np.testing.assert_allclose(c.u, [run.log[name][k] for name in m.inputs], rtol=1e-9, atol=1e-12)


def test_wheel_commands_batched_equal_one_by_one_and_name_every_wheel():
    m = nmm.Model.builtin("ackermann_ur5")
    info = m.wheel_info()
    assert info["wheels"] == ["rear_left", "rear_right", "front_left", "front_right"]
    assert (info["delta_m"], info["delta_s"]) == (1, 1) and info["has_rates"]
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.5, 0.5, (5, m.nq))
    u_p = rng.uniform(-1, 1, (5, 1))
    u_phi = rng.uniform(-1, 1, (5, 1))
    batch = m.wheel_commands(q, u_p, u_phi=u_phi)
    assert batch["angles"].shape == (5, 4) and batch["singularity"].shape == (5,)
    for i in range(5):
        one = m.wheel_commands(q[i], u_p[i], u_phi=u_phi[i])
        for key in ["angles", "speeds", "rates", "steering_rates"]:
            assert np.array_equal(one[key], batch[key][i]), key
    # The rear wheels' rotation rate is their rim speed over the 0.1 m radius.
    assert np.allclose(batch["rates"][:, :2], batch["speeds"][:, :2] / 0.1, rtol=0, atol=1e-12)
    # A base without radii has no rates; castors need their angles.
    assert nmm.Model.builtin("car_2r").wheel_commands(np.zeros(6), [1.0])["rates"] is None
    c = nmm.Model.builtin("diffdrive_castors_2r").wheel_commands(np.zeros(5), [1.0, 0.0], psi=[0.0, 1.5])
    assert c["castor_rates"].shape == (2,) and c["castor_rates"][1] < 0
    with pytest.raises(ValueError, match="psi"):
        nmm.Model.builtin("diffdrive_castors_2r").wheel_commands(np.zeros(5), [1.0, 0.0], psi=[0.0])


def test_empty_batches_return_empty_arrays_of_the_right_shape():
    m = nmm.Model.builtin("car_2r")
    q0 = np.zeros((0, 6))
    for name, args, shape in [
        ("a", (q0, np.zeros((0, 1))), (0, 2, 4)),
        ("b", (q0, np.zeros((0, 2)), np.zeros((0, 1))), (0, 2)),
        ("wheel_angles", (q0, np.zeros((0, 1))), (0, 2)),
        ("wheel_speeds", (q0, np.zeros((0, 1))), (0, 2)),
        ("a", (np.zeros(6), np.zeros((0, 1))), (0, 2, 4)),
    ]:
        out = getattr(m, name)(*args)
        assert out.shape == shape, (name, out.shape)
    assert m.wheel_commands(q0, np.zeros((0, 1)))["angles"].shape == (0, 2)


def test_check_refuses_zero_points():
    with pytest.raises(ValueError, match="between 1 and 100000"):
        nmm.Model.builtin("car_2r").check(points=0)


def test_command_repr_reads_as_python():
    m = nmm.Model.builtin("car_2r")
    cmd = nmm.Law.dynamic(m, kp=1.0, kd=2.0).step(np.zeros(6), t=[1.0, -1.0], t_dot=[0.0, 0.0], dt=1e-3)
    assert repr(cmd).endswith("failed=False)"), repr(cmd)


def test_law_and_scenario_dicts_take_numpy_values_and_name_a_bad_field():
    m = nmm.Model.builtin("car_2r")
    # NumPy arrays and scalars in a law's dict (gains) and a scenario's (initial, points).
    law = nmm.Law(m, {"law": {"kind": "dynamic", "kp": np.array([1.0, 1.0]), "kd": np.float64(2.0),
                              "dm": 1, "dp": np.int64(1)},
                      "filter": {"kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2}})
    assert not law.step(np.zeros(6), t=[1.0, -1.0], t_dot=[0.0, 0.0]).failed
    with open(Path(__file__).resolve().parents[2] / "scenarios" / "paper_law10.json") as f:
        s = json.load(f)
    s["initial"] = np.zeros(6)
    s["duration"] = np.float32(0.5)
    assert nmm.run(s).summary["failed_steps"] == 0
    # NaN, infinity and huge integers are refused naming the field.
    for bad, field in [(float("nan"), "law.kd"), (float("inf"), "law.kd"), (10 ** 30, "law.kd")]:
        with pytest.raises(nmm.ModelError, match=f"`{field}`"):
            nmm.Law(m, {"law": {"kind": "dynamic", "kp": 1.0, "kd": bad, "dm": 1, "dp": 1},
                        "filter": {"kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2}})
