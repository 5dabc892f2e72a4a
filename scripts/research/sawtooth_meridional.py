#!/usr/bin/env python3
"""What a global search reaches on a rotational saw-tooth target in a first-bounce 2D model, and why that model misleads.

Research aid for the open "any reachable distribution" criterion of the inverse design (README:
Inverse design, the saw-tooth targets of `reflector experiment unseen`). Not part of the tool or
its tests; needs NumPy (`apt-get install python3-numpy`).

The model: a point lamp on the axis of a surface of revolution sends every ray in a meridional
plane, and a mirror keeps it there, so the far field of a polyline profile is exact in 2D. Here
only the first bounce is followed and nothing is shadowed (the paper's fast hypotheses): a
segment seen from the lamp between emission angles phi_a and phi_b (from the nadir) sends the
flux 2 pi I0 R sin(phi) dphi of each angle to 2 beta + pi - phi (beta the segment's slope), its
absolute value being gamma. The profile is read from a heights CSV (the row through the centre,
x >= 0), the target is the same model's far field of that profile (so the target is reachable
exactly, without noise), and the start is the problem's sphere (radius 60 mm, centre 0).

Measured (2026-12-23, targets 1 and 3 of `experiment unseen --problem circle.json`-like runs,
64 x 64, 32 profile heights, 2.5 degree gamma bins):
  - scans (every height over [0, 70] mm in 0.5 mm steps, the others fixed, until no gain):
    0.134 / 0.241 of the start (with adjacent pairs over a 2 mm grid after them, target 1:
    0.105), 19 mm RMS from the target's profile -- the pattern the tool's traced 3D designs show
    (0.162 / 0.243 at 300 s);
  - CMA-ES (lambda 48, sigma0 8 mm): 0.27 for target 1, a local basin;
  - annealing with one height moved at a time (incremental: two segments re-binned per move):
    from the scans at 1 % of the start's error, 100 k moves (this script's `--scan --anneal
    100000 --t0 0.01`, 7 s): 0.075 / 0.093; cold from the start at 5 %, 3 M moves: 0.041 /
    0.068, every such design 13-23 mm RMS from the target's profile.
  - But the first-bounce model is exploited: traced in 2D with shadows and up to 8 bounces
    (200 000 rays, against the target profile traced alike), the scans' designs measure 0.566 /
    0.453 of the start and the annealed ones 0.356 / 0.442. The same in the tool: one-knot
    annealing of the conic start's winner in the paper's model (bounces 0; 60 000 moves in 20 s,
    0.33 ms a move on the 64 x 64 circle thanks to the replay of unmoved triangles) took target
    1 from 131.7 to 48.6 there, but the design measured 189.9 with the problem's 4 bounces and
    the pole disc (tried and not kept). A one-knot move with 4 bounces costs 20 ms (no replay).
So a global search for these targets needs a model with the reflector's shadows that is cheap
under one-knot moves (a visibility that is updated locally); the first-bounce model is not one.

Usage:
  python3 scripts/research/sawtooth_meridional.py HEIGHTS.csv [--scan] [--anneal MOVES]
      [--t0 FRACTION] [--seed S]
"""

import argparse
import math
import time

import numpy as np

LAMP_Z = 15.0        # mm, the lamp's height over the rim plane (circle.json)
RIM_MM = 80.0        # the border's radius
CASE_MM = 70.0       # the case height
FLUX_LM = 1500.0
REFLECTANCE = 0.92
I0 = FLUX_LM / (4.0 * math.pi)
EDGES = np.linspace(0.0, 180.0, 73)
OMEGA = 2.0 * math.pi * (np.cos(np.radians(EDGES[:-1])) - np.cos(np.radians(EDGES[1:])))


def load_profile(path):
    """Radii and heights along the lattice row next to the centre, x >= 0 (fixed points skipped)."""
    rows = [line.strip() for line in open(path) if line.strip() and not line.startswith('#')]
    grid = [[None if v == '-' else float(v) for v in row.split(',')] for row in rows]
    nx, ny = len(grid[0]), len(grid)
    xs, ys = np.linspace(-RIM_MM, RIM_MM, nx), np.linspace(-RIM_MM, RIM_MM, ny)
    row = ny // 2
    radii, heights = [], []
    for k in range(nx // 2, nx):
        if grid[row][k] is not None:
            radii.append(math.hypot(xs[k], ys[row]))
            heights.append(grid[row][k])
    return np.array(radii), np.array(heights)


def segment_flux(ra, za, rb, zb, samples=32):
    """Per segment (arrays), the flux it reflects into each gamma bin (lm), first bounce."""
    phi_a, phi_b = np.arctan2(ra, LAMP_Z - za), np.arctan2(rb, LAMP_Z - zb)
    beta = np.arctan2(zb - za, rb - ra)
    lo, hi = np.minimum(phi_a, phi_b), np.maximum(phi_a, phi_b)
    f = (np.arange(samples) + 0.5) / samples
    phi = lo[:, None] + (hi - lo)[:, None] * f[None, :]
    weight = I0 * 2.0 * math.pi * np.sin(phi) * ((hi - lo)[:, None] / samples) * REFLECTANCE
    out = (2.0 * beta[:, None] + math.pi - phi + math.pi) % (2.0 * math.pi) - math.pi
    bins = np.clip((np.degrees(np.abs(out)) / 2.5).astype(int), 0, 71)
    flux = np.zeros((len(ra), 72))
    np.add.at(flux, (np.repeat(np.arange(len(ra)), samples), bins.ravel()), weight.ravel())
    return flux


class Profile:
    def __init__(self, radii, target):
        self.r = np.concatenate([[0.0], radii, [RIM_MM]])
        self.target = target

    def segments(self, z):
        zf = np.concatenate([[z[0]], z, [0.0]])  # a flat cap over the lamp, the rim at 0
        return segment_flux(self.r[:-1], zf[:-1], self.r[1:], zf[1:])

    def error(self, flux_sum):
        return math.sqrt(np.sum(OMEGA * (flux_sum / OMEGA - self.target) ** 2))

    def far_field(self, z):
        return self.segments(z).sum(0) / OMEGA


def scan(model, z, step=0.5):
    e = model.error(model.segments(z).sum(0))
    candidates = np.arange(0.0, CASE_MM + 1e-9, step)
    while True:
        gained = False
        for k in range(len(z)):
            for c in candidates:
                trial = z.copy()
                trial[k] = c
                et = model.error(model.segments(trial).sum(0))
                if et < e - 1e-9:
                    e, z, gained = et, trial, True
        if not gained:
            return z, e


def anneal(model, z, moves, t0_fraction, e_start, seed):
    rng = np.random.default_rng(seed)
    flux = model.segments(z)
    total = flux.sum(0)
    e = model.error(total)
    best, best_z = e, z.copy()
    t0, t1 = t0_fraction * e_start, 5e-4 * e_start
    n = len(z)
    for move in range(moves):
        temperature = t0 * (t1 / t0) ** (move / moves)
        k = rng.integers(n)
        trial = z.copy()
        trial[k] = np.clip(z[k] + rng.normal() * rng.choice([0.5, 2.0, 6.0]), 0.0, CASE_MM)
        zf = np.concatenate([[trial[0]], trial, [0.0]])
        touched = np.array([0, 1] if k == 0 else [k, k + 1])
        new = segment_flux(model.r[touched], zf[touched], model.r[touched + 1], zf[touched + 1])
        trial_total = total - flux[touched].sum(0) + new.sum(0)
        et = model.error(trial_total)
        if et < e or rng.random() < math.exp(-(et - e) / temperature):
            z, e, total = trial, et, trial_total
            flux[touched] = new
            if e < best:
                best, best_z = e, z.copy()
    return best_z, best


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('heights')
    parser.add_argument('--scan', action='store_true', help='scan every height first')
    parser.add_argument('--anneal', type=int, default=0, help='moves of one-height annealing')
    parser.add_argument('--t0', type=float, default=0.05, help='starting temperature, share of the start error')
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args()
    radii, heights = load_profile(args.heights)
    model = Profile(radii, target=np.zeros(72))
    model.target = model.far_field(heights)
    z = np.minimum(np.sqrt(np.maximum(0.0, 60.0 ** 2 - radii ** 2)), CASE_MM)
    e_start = model.error(model.segments(z).sum(0))
    started = time.time()
    report = lambda what, z, e: print(f'{what}: {e / e_start:.4f} of the start, '
                                      f'{np.sqrt(np.mean((z - heights) ** 2)):.1f} mm RMS from the target, '
                                      f'{time.time() - started:.0f} s', flush=True)
    report('start', z, e_start)
    if args.scan:
        z, e = scan(model, z)
        report('scans', z, e)
    if args.anneal > 0:
        z, e = anneal(model, z, args.anneal, args.t0, e_start, args.seed)
        report('annealed', z, e)


if __name__ == '__main__':
    main()
