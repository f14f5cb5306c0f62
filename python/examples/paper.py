"""The paper's Sect. V-A case study from Python: the four runs of `cargo run --release`, their
table, and (with matplotlib installed) the end-effector paths against the desired line.

    python python/examples/paper.py [--plot paper.png]
"""

import argparse
from pathlib import Path

import nmm

ROOT = Path(__file__).resolve().parents[2]
RUNS = ["paper_law5", "paper_law8", "paper_law8_alpha025", "paper_law10"]


def cell(x, fmt):
    return "-" if x is None else format(x, fmt)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plot", help="write the paths to this PNG (needs matplotlib)")
    args = parser.parse_args()
    runs = {name: nmm.run(ROOT / "scenarios" / f"{name}.json") for name in RUNS}
    print(f"{'scenario':<22} {'law':>4} {'rms e':>8} {'final e':>8} {'min H':>9} {'at t':>7} {'lost at':>8} {'filtered':>8} {'max |u_φ|':>9}")
    for name, run in runs.items():
        s = run.summary
        print(
            f"{name:<22} {s['law']:>4} {s['rms_error']:>8.4f} {s['final_error']:>8.4f} {s['min_h']:>9.2e} "
            f"{s['min_h_time']:>7.2f} {cell(s['tracking_lost'], '8.2f'):>8} {cell(s['first_filtered'], '8.2f'):>8} "
            f"{s['max_steering_rate']:>9.3f}"
        )
    if not args.plot:
        return
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    fig, ax = plt.subplots(figsize=(6, 6))
    first = next(iter(runs.values())).log
    ax.plot(first["x_ee_d"], first["y_ee_d"], "k--", label="desired")
    for name, run in runs.items():
        ax.plot(run.log["x_ee"], run.log["y_ee"], label=name)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend()
    fig.savefig(args.plot, dpi=100)
    print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
