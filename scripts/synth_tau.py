#!/usr/bin/env python3
"""Synthetic bench measurements of the ceiling effect for `arslrm fit-tau`
(standard library only): eq. (9), tau = 1 / (1 - (1/k1) (R / (z + k2))^2),
with known coefficients, read the way the paper's bench gives them: per
command level a few free-air rows (empty distance: `inf`) and a sweep of
distances, every thrust reading with Gaussian noise of a fixed fraction of
itself.

    python3 scripts/synth_tau.py > scenarios/measurements/ceiling-synthetic.csv

The defaults are the paper's fit (k1 = 6.924, k2 = 3.782 cm), R = 0.19 m,
free-air thrusts 8, 12, 16 N, 3 free-air rows and 11 distances z/R = 0.5 ..
1.5 per level, 1 % noise, seed 2020.
"""

import argparse
import random


def tau_ceiling(z, r, k1, k2_m):
    """Eq. (9), lengths in metres."""
    return 1.0 / (1.0 - (r / (z + k2_m)) ** 2 / k1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k1", type=float, default=6.924)
    ap.add_argument("--k2-cm", type=float, default=3.782)
    ap.add_argument("--radius", type=float, default=0.19, help="rotor radius R [m]")
    ap.add_argument("--free", type=float, nargs="+", default=[8.0, 12.0, 16.0],
                    help="free-air thrust per command level [N]")
    ap.add_argument("--references", type=int, default=3, help="free-air rows per level")
    ap.add_argument("--distances", type=int, default=11, help="distances per level")
    ap.add_argument("--z-over-r", type=float, nargs=2, default=[0.5, 1.5])
    ap.add_argument("--noise", type=float, default=0.01, help="relative noise on each reading")
    ap.add_argument("--seed", type=int, default=2020)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    read = lambda f: f * (1.0 + a.noise * rng.gauss(0.0, 1.0))
    lo, hi = a.z_over_r
    print(f"# Synthetic ceiling-effect bench data: scripts/synth_tau.py --seed {a.seed}")
    print(f"# eq. (9) with k1 = {a.k1}, k2 = {a.k2_cm} cm, R = {a.radius} m; free-air thrust"
          f" {', '.join(f'{f:g}' for f in a.free)} N (command = that thrust);")
    print(f"# z/R = {lo:g}..{hi:g}; {a.noise * 100:g} % Gaussian noise on every reading,"
          " free-air rows included (distance inf).")
    print("command,distance,thrust")
    for free in a.free:
        for _ in range(a.references):
            print(f"{free:g},inf,{read(free):.4f}")
        for i in range(a.distances):
            z = a.radius * (lo + (hi - lo) * i / (a.distances - 1))
            t = free * tau_ceiling(z, a.radius, a.k1, a.k2_cm / 100.0)
            print(f"{free:g},{z:.4f},{read(t):.4f}")


if __name__ == "__main__":
    main()
