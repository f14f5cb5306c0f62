#!/usr/bin/env python3
"""The accuracy of so3.rs's `half_angle` (atan2(n, w) for n > 0, w >= 0) against the exact value.

The same double-precision arithmetic as the Rust function, in Python floats (IEEE doubles,
rounded to nearest, no fused multiply-add), at random points of the first quadrant of the unit
circle (|v| and w of unit quaternions), measured in ulps of the exact value by mpmath; glibc's
`atan2` (Python's math.atan2) alongside. The Rust test checks the function within an ulp of
glibc's; this gives both distances to the truth.

    python3 runtime/src/so3_arctangent.py
"""
import math
import random

import mpmath as mp

mp.mp.prec = 120
# fdlibm's coefficients, as in so3.rs's ATAN.
A = [
    0.3333333333333293, -0.19999999999876483, 0.14285714272503466, -0.11111110405462356,
    0.09090887133436507, -0.0769187620504483, 0.06661073137387531, -0.058335701337905735,
    0.049768779946159324, -0.036531572744216916, 0.016285820115365782,
]
ATAN_HALF = (0.4636476090008061, 2.2698777452961687e-17)
QUARTER_PI = (0.7853981633974483, 3.061616997868383e-17)
ATAN_TWO = (1.1071487177940904, 9.40447137356638e-17)
HALF_PI = (1.5707963267948966, 6.123233995736766e-17)


def half_angle(n, w):
    """so3.rs's half_angle, operation for operation."""
    steep = n > w
    t = w / n if steep else n / w
    if t < 0.4375:
        u, base = t, (HALF_PI if steep else (0.0, 0.0))
    elif t < 0.6875:
        u, base = (2.0 * t - 1.0) / (2.0 + t), (ATAN_TWO if steep else ATAN_HALF)
    else:
        u, base = (t - 1.0) / (t + 1.0), QUARTER_PI
    if steep:
        u = -u
    z = u * u
    z2 = z * z
    odd = z * (A[0] + z2 * (A[2] + z2 * (A[4] + z2 * (A[6] + z2 * (A[8] + z2 * A[10])))))
    even = z2 * (A[1] + z2 * (A[3] + z2 * (A[5] + z2 * (A[7] + z2 * A[9]))))
    return base[0] - ((u * (odd + even) - base[1]) - u)


def main():
    r = random.Random(20261218)
    ours = glibc = 0.0
    for _ in range(100_000):
        phi = r.uniform(1e-6, math.pi / 2)
        n, w = math.sin(phi), max(math.cos(phi), 0.0)
        exact = mp.atan2(mp.mpf(n), mp.mpf(w))
        ulp = math.ulp(float(exact))
        ours = max(ours, float(abs(mp.mpf(half_angle(n, w)) - exact)) / ulp)
        glibc = max(glibc, float(abs(mp.mpf(math.atan2(n, w)) - exact)) / ulp)
    print(f"100,000 points: half_angle within {ours:.2f} ulp of the exact value, glibc's atan2 within {glibc:.2f}")


if __name__ == "__main__":
    main()
