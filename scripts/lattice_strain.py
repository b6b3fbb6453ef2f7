#!/usr/bin/env python3
"""What the exact Taylor-Green flow does to a particle lattice, with no SPH in it.

Advects the start lattice of `sphbench run --scene taylor-green --nx N` (cell-centred,
spacing dx = 1/N) with the exact velocity (RK4), and prints at each sample time the
share of particles whose nearest neighbour is closer than 0.7 dx (the `close_fraction`
of series.csv, bounded at 1 % by the clumping rule) and the closest pair over dx. The
start is the axis-aligned lattice (`taylor-green-aligned`), or with --turned the lattice
turned by atan(3/4) that `taylor-green` starts on (nx a multiple of 5), whose nearest
neighbours lie 36.87 degrees off the strain axes.

With --series it prints beside them the SPH run's own columns, read from that series.csv.

    python3 scripts/lattice_strain.py [--nx 50] [--re 100] [--t-end 0.4] [--turned]
        [--series out/series.csv]

Pure Python (no numpy): about a second at nx = 50.
"""
import argparse, csv, math


def velocity(x, y, t, b):
    e = math.exp(b * t)
    return (-e * math.cos(2 * math.pi * x) * math.sin(2 * math.pi * y),
            e * math.sin(2 * math.pi * x) * math.cos(2 * math.pi * y))


def rk4(p, t, dt, b):
    """One RK4 step of every particle along the exact flow."""
    out = []
    for x, y in p:
        k1 = velocity(x, y, t, b)
        k2 = velocity(x + dt / 2 * k1[0], y + dt / 2 * k1[1], t + dt / 2, b)
        k3 = velocity(x + dt / 2 * k2[0], y + dt / 2 * k2[1], t + dt / 2, b)
        k4 = velocity(x + dt * k3[0], y + dt * k3[1], t + dt, b)
        out.append((x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
                    y + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])))
    return out


def nearest(p, dx):
    """Nearest-neighbour distance of each particle over dx, periodic unit square, cell list."""
    nc = max(3, int(1 / (1.5 * dx)))
    cells = {}
    q = [(x % 1.0, y % 1.0) for x, y in p]
    for i, (x, y) in enumerate(q):
        cells.setdefault((int(x * nc) % nc, int(y * nc) % nc), []).append(i)
    out = []
    for i, (x, y) in enumerate(q):
        cx, cy, best = int(x * nc) % nc, int(y * nc) % nc, math.inf
        for ox in (-1, 0, 1):
            for oy in (-1, 0, 1):
                for j in cells.get(((cx + ox) % nc, (cy + oy) % nc), ()):
                    if j != i:
                        rx, ry = x - q[j][0], y - q[j][1]
                        rx, ry = rx - round(rx), ry - round(ry)
                        best = min(best, rx * rx + ry * ry)
        out.append(math.sqrt(best) / dx)
    return out


def lattice(nx, turned):
    """The start of `taylor-green-aligned`, or of `taylor-green` (BoxGeometry::turned_fluid)."""
    if not turned:
        return [((i + 0.5) / nx, (j + 0.5) / nx) for j in range(nx) for i in range(nx)]
    n = 5 * nx
    return [(((a + 2.5) % n) / n, ((b + 2.5) % n) / n)
            for b in range(n) for a in range(n) if (4 * a + 3 * b) % 25 == 0]


def sph_series(path):
    with open(path) as f:
        return [(float(r["t"]), float(r["close_fraction"]), float(r["min_pair_over_dx"]))
                for r in csv.DictReader(f)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nx", type=int, default=50)
    ap.add_argument("--re", type=float, default=100.0)
    ap.add_argument("--t-end", type=float, default=0.4)
    ap.add_argument("--every", type=float, default=0.02, help="sample interval")
    ap.add_argument("--turned", action="store_true", help="the lattice turned by atan(3/4)")
    ap.add_argument("--series", help="an SPH run's series.csv to print beside the flow map")
    a = ap.parse_args()
    if a.nx < 4 or a.t_end <= 0 or a.every <= 0:
        ap.error("--nx must be at least 4, --t-end and --every positive")
    if a.turned and a.nx % 5:
        ap.error("--turned: the turned lattice fits the periodic box only when nx is a multiple of 5")
    b = -8 * math.pi ** 2 / a.re
    p = lattice(a.nx, a.turned)
    dx = 1 / math.sqrt(len(p))
    try:
        sph = sph_series(a.series) if a.series else None
    except (OSError, KeyError, ValueError) as e:
        ap.error(f"--series {a.series}: not a readable series.csv ({e})")
    steps = max(1, round(a.every / 0.002))
    dt = a.every / steps
    head = "| t | exact map: close fraction | exact map: closest pair / dx |"
    print(head + (" SPH: close fraction | SPH: closest pair / dx |" if sph else ""))
    print("|---" * (5 if sph else 3) + "|")
    t = 0.0
    for k in range(int(a.t_end / a.every + 1e-9) + 1):
        nn = nearest(p, dx)
        row = f"| {t:.2f} | {100 * sum(d < 0.7 for d in nn) / len(nn):.1f} % | {min(nn):.2f} |"
        if sph:
            s = min(sph, key=lambda r: abs(r[0] - t))
            row += f" {100 * s[1]:.1f} % | {s[2]:.2f} |"
        print(row)
        for _ in range(steps):
            p = rk4(p, t, dt, b)
            t += dt
        t = (k + 1) * a.every


if __name__ == "__main__":
    main()
