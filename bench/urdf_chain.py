#!/usr/bin/env python3
"""Writes a spatial URDF chain of N revolute joints (random unit axes and origins, seeded) and
a model file that puts it on car_2r's car-like base with the geometric pose task (sigma_t = 6),
as a user's long arm would be; prints the model file's path. bench/measure.sh times
`nmm ops` on it.

    python3 bench/urdf_chain.py N DIR [SEED]
"""
import json
import math
import pathlib
import random
import sys


def main():
    n, folder = int(sys.argv[1]), pathlib.Path(sys.argv[2])
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else n)
    folder.mkdir(parents=True, exist_ok=True)
    links = [f'  <link name="l{k}"/>' for k in range(n + 1)]
    joints = []
    for k in range(1, n + 1):
        axis = [rng.gauss(0, 1) for _ in range(3)]
        norm = math.sqrt(sum(a * a for a in axis))
        xyz = " ".join(f"{rng.uniform(-0.1, 0.1):.4f}" for _ in range(2)) + f" {rng.uniform(0.05, 0.15):.4f}"
        rpy = " ".join(f"{rng.uniform(-0.5, 0.5):.4f}" for _ in range(3))
        joints.append(
            f'  <joint name="q{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{" ".join(f"{a / norm:.6f}" for a in axis)}"/>'
            f'<limit lower="-3" upper="3" effort="1" velocity="2"/></joint>'
        )
    urdf = folder / f"chain{n}.urdf"
    urdf.write_text('<robot name="chain">\n' + "\n".join(links + joints) + "\n</robot>\n")
    model = {
        "name": f"urdf_chain_{n}",
        "parameters": {"l": 0.7},
        "arm": {"kind": "urdf", "urdf": urdf.name, "root": "l0", "tip": f"l{n}", "mount": [0.3, 0, 0.4]},
        "base": {"kind": "car_like", "drive": "front", "wheelbase": "l"},
        "task": {"kind": "spatial_pose", "orientation": "geometric"},
    }
    path = folder / f"chain{n}.json"
    path.write_text(json.dumps(model, indent=2) + "\n")
    print(path)


if __name__ == "__main__":
    main()
