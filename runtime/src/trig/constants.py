#!/usr/bin/env python3
"""Derives the constants of nmm-runtime's trig kernels (runtime/src/trig/*.rs) with mpmath.

Prints, for checking against the Rust sources:
- the Cody–Waite splits of π/2: f64 in 33-bit pieces (n · piece exact for |n| < 2^20),
  f32 in 12-bit pieces (exact for |n| < 2^12), each with the rounded remainder;
- the bits of 2/π as 32-bit words for the f32 Payne–Hanek reduction, and π/2 · 2^62;
- near-minimax f32 polynomials for sin and cos on [-π/4, π/4], fitted here by a Remez
  exchange on the relative error (the f64 kernels use fdlibm's published coefficients).

    python3 runtime/src/trig/constants.py
"""
import mpmath as mp

mp.mp.prec = 400
PIO2 = mp.pi / 2


def split(value, bits, pieces, fmt_bits):
    """Pieces of `value` with `bits` significant bits each, then the remainder rounded to
    a float of `fmt_bits` significand bits."""
    out, rest = [], value
    for _ in range(pieces):
        e = mp.floor(mp.log(abs(rest), 2))
        scale = mp.mpf(2) ** (bits - 1 - e)
        piece = mp.floor(rest * scale) / scale
        out.append(piece)
        rest -= piece
    e = mp.floor(mp.log(abs(rest), 2))
    scale = mp.mpf(2) ** (fmt_bits - 1 - e)
    out.append(mp.nint(rest * scale) / scale)
    return out


def show(name, values):
    for i, v in enumerate(values):
        print(f"{name}[{i}] = {mp.nstr(v, 25)}  hex {float(v).hex()}")


show("f64 pio2", split(PIO2, 33, 3, 53))
show("f64 pio2 one piece and rest", split(PIO2, 33, 1, 53))
show("f32 pio2 one piece and rest", split(PIO2, 12, 1, 24))
show("f32 pio2", split(PIO2, 12, 3, 24))

two_over_pi = 2 / mp.pi
words = []
frac = two_over_pi
for _ in range(8):
    frac *= 2**32
    w = int(mp.floor(frac))
    words.append(w)
    frac -= w
print("2/pi words:", ", ".join(f"0x{w:08x}" for w in words))
print("pi/2 * 2^62 =", hex(int(mp.floor(PIO2 * mp.mpf(2) ** 62))))


def remez(func, degree_terms, lo, hi, rounds=30):
    """Coefficients c_k of p(z) = sum c_k z^k, z = x², minimising the largest relative error
    of `func(x, p(x²))` on [lo, hi] (equioscillation by exchange on a dense grid)."""
    import numpy as np

    n = degree_terms
    grid = [lo + (hi - lo) * (1 - mp.cos(mp.pi * k / 4000)) / 2 for k in range(4001)]
    xs = [grid[int(i * 4000 / (n))] for i in range(n + 1)]
    for _ in range(rounds):
        # Solve target(x) - p(x²) w(x) = (-1)^i E.
        a = mp.matrix(n + 1, n + 1)
        b = mp.matrix(n + 1, 1)
        for i, x in enumerate(xs):
            t, w = func(x)
            for k in range(n):
                a[i, k] = w * x ** (2 * k)
            a[i, n] = (-1) ** i
            b[i] = t
        sol = mp.lu_solve(a, b)
        c = [sol[k] for k in range(n)]
        err = []
        for x in grid:
            t, w = func(x)
            err.append((t - w * sum(ck * x ** (2 * k) for k, ck in enumerate(c))))
        # New extrema: one per sign run.
        ext, run = [], [0]
        for i in range(1, len(grid)):
            if mp.sign(err[i]) == mp.sign(err[run[0]]):
                run.append(i)
            else:
                ext.append(max(run, key=lambda j: abs(err[j])))
                run = [i]
        ext.append(max(run, key=lambda j: abs(err[j])))
        if len(ext) < n + 1:
            break
        ext = sorted(ext, key=lambda j: -abs(err[j]))[: n + 1]
        xs = [grid[j] for j in sorted(ext)]
    return c, max(abs(e) for e in err)


# sin x = x + x³ P(x²): fit P to (sin x - x) / x³ with relative weight on sin x.
lo, hi = mp.mpf(10) ** -4, mp.pi / 4
c, e = remez(lambda x: ((mp.sin(x) - x) / x**3 * x**3 / mp.sin(x), x**3 / mp.sin(x)), 3, lo, hi)
print("f32 sin x + x^3 P(x^2), P =", [float(mp.mpf(float(v))) for v in c], "max rel err", mp.nstr(e, 5))
# cos x = 1 - x²/2 + x⁴ Q(x²).
c, e = remez(lambda x: ((mp.cos(x) - 1 + x**2 / 2) / mp.cos(x), x**4 / mp.cos(x)), 3, lo, hi)
print("f32 cos 1 - x^2/2 + x^4 Q(x^2), Q =", [float(v) for v in c], "max rel err", mp.nstr(e, 5))
