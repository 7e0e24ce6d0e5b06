"""Cost of the MF 6.1 tire against the thesis tire, and of the full-car rhs on each.

Run: python benchmarks/tire.py [--repeat N] [--json] [--terms]

Prints, measured in one run on one core (compile excluded; the fastest of repeated
batches, the least disturbed on a shared machine; all per-tire loops are taken in turn
in every round, so that their ratios compare batches run under the same load):
the cost of one combined-slip tire evaluation (Fx, Fy) of the thesis tire
(rollover.physics.tire.tire_forces_mu) and of the MF 6.1 tire (rollover.physics.mf61 through the corner
dispatch, aligning torque off) fitted to tall_suv's thesis tire (rollover.vehicle.tire_fit), over a
spread of loads and slips, their ratio; the same for tests/data/tires/sample_mf61.tir,
whose every term is non-zero (no shortcut applies); and the
cost of one full-car right-hand side of tall_suv with each of the three tires (the rhs
evaluates its four corners' tires in it) and the ratios to the thesis tire's.

The per-tire loops are compiled twice. With the hot path's flags (``rollover.runtime.jit.jit(model=
True)``, the full-car rhs's: fast-math, numpy error model) the thesis tire and the corner
dispatch, which numba inlines into their caller, are compiled as in the rhs; this is the
comparison the keys without a suffix report. With numba's default flags (no fast-math,
Python error model: the earlier version of this script) the inlined thesis tire loses
fast-math while the MF kernel, a call compiled with its own flags, does not; those keys end
in ``_default_flags``.

``--terms`` prints instead where the every-term file's time goes: its per-tire cost (hot-path
flags) with groups of terms switched off one after another (each group's exact shortcut in
the kernel then applies), interleaved with the thesis tire.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

from rollover import Road, load_vehicle
from rollover.integration.records import rhs_arguments
from rollover.maneuvers import standard as M
from rollover.models import full_car as FC
from rollover.physics import mf61
from rollover.physics import params as P
from rollover.physics.tire import corner_tire_forces, tire_forces_mu
from rollover.runtime.jit import jit
from rollover.units import KMH
from rollover.vehicle.tire_fit import fit_mf61_to_thesis

# a file with every MF 6.1 term non-zero (shifts, combined-slip curvatures, pressure)
SAMPLE = Path(__file__).resolve().parents[1] / "tests" / "data" / "tires" / "sample_mf61.tir"


def tire_inputs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Loads, slip ratios, slip angles and cambers of ``n`` evaluations (seed 1)."""
    rng = np.random.default_rng(1)
    fz = rng.uniform(1000.0, 10000.0, n)
    lam = rng.uniform(-0.1, 0.1, n)
    alpha = rng.uniform(-0.2, 0.2, n)
    camber = rng.uniform(-0.05, 0.05, n)
    return fz, lam, alpha, camber


def _thesis_loop(p, fz, lam, alpha, camber):
    acc = 0.0
    for i in range(fz.shape[0]):
        fa, fb = tire_forces_mu(p, fz[i], lam[i], alpha[i], camber[i], 1.0)
        acc += fa + fb
    return acc


def _dispatch_loop(p, fz, lam, alpha, camber):
    acc = 0.0
    for i in range(fz.shape[0]):
        fa, fb = corner_tire_forces(p, True, fz[i], lam[i], alpha[i], camber[i], 1.0)
        acc += fa + fb
    return acc


# the same loops compiled with the full-car rhs's flags and with numba's defaults
_thesis_batch = jit(model=True, cache=False)(_thesis_loop)
_dispatch_batch = jit(model=True, cache=False)(_dispatch_loop)
_thesis_batch_default = njit(cache=False)(_thesis_loop)
_dispatch_batch_default = njit(cache=False)(_dispatch_loop)


@njit(cache=False)
def _rhs_batch(n, x, args, aux, dx):
    acc = 0.0
    for k in range(n):
        FC.full_car_rhs(1.0 + 1e-4 * k, x, args, aux, dx)
        acc += dx[FC.ROLL_RATE]
    return acc


def _fastest_ns(fn, n_items: int, repeat: int) -> float:
    fn()
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        fn()
        samples.append((time.perf_counter_ns() - t0) / n_items)
    return min(samples)  # the least disturbed batch: the machine is shared


def _fastest_interleaved_ns(fns: dict, n_items: int, repeat: int) -> dict:
    """The fastest batch of each function, the functions taken in turn in every round: on
    a shared machine each ratio then compares batches run under the same load."""
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, math.inf)
    for _ in range(repeat):
        for key, fn in fns.items():
            t0 = time.perf_counter_ns()
            fn()
            best[key] = min(best[key], (time.perf_counter_ns() - t0) / n_items)
    return best


# groups of the every-term file's coefficients set to the value that lets a shortcut apply,
# switched off cumulatively (--terms)
TERM_GROUPS = (
    ("combined-slip shifts RHX1, RHY1, RHY2 (no G0 normalisers)", {"RHX1": 0.0, "RHY1": 0.0, "RHY2": 0.0}),
    (
        "combined-slip weights' E = 0, C = 1 (1/sqrt(1 + (Bx)^2))",
        {"REX1": 0.0, "REX2": 0.0, "REY1": 0.0, "REY2": 0.0, "RCX1": 1.0, "RCY1": 1.0},
    ),
    ("kappa-induced side force RVY1-3", {"RVY1": 0.0, "RVY2": 0.0, "RVY3": 0.0}),
    ("PKX3 (the exp of K_x kappa)", {"PKX3": 0.0}),
    (
        "pure-slip curvatures PEX1-3, PEY1-2 (E = 0)",
        {"PEX1": 0.0, "PEX2": 0.0, "PEX3": 0.0, "PEY1": 0.0, "PEY2": 0.0},
    ),
)


def _term_profile(p_thesis, p_sample, fz, lam, alpha, camber, repeat: int) -> None:
    blocks = {"every term non-zero": p_sample}
    p = p_sample.copy()
    block = p[P.MF_FRONT : P.MF_FRONT + mf61.N_COEFFICIENTS]  # a view: derive() fills it in place
    for label, values in TERM_GROUPS:
        for name, value in values.items():
            block[getattr(mf61, name)] = value
        mf61.derive(block)
        blocks["+ off: " + label] = p.copy()
    loops = {"thesis": lambda: _thesis_batch(p_thesis, fz, lam, alpha, camber)}
    for label, q in blocks.items():
        loops[label] = lambda q=q: _dispatch_batch(q, fz, lam, alpha, camber)
    best = _fastest_interleaved_ns(loops, fz.shape[0], repeat)
    print(f"{'thesis tire (tire_forces_mu)':64s} {best['thesis']:6.1f} ns")
    previous = None
    for label in blocks:
        saved = "" if previous is None else f"  ({previous - best[label]:+5.1f} ns saved)"
        print(f"{label:64s} {best[label]:6.1f} ns  {best[label] / best['thesis']:.2f}x{saved}")
        previous = best[label]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=41)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--terms", action="store_true", help="where the every-term file's time goes")
    args = ap.parse_args()
    thesis = load_vehicle("tall_suv")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fit.tir"
        path.write_text(fit_mf61_to_thesis(thesis), encoding="utf-8")
        mf = thesis.with_changes(tire={"model": "mf61", "file": str(path)})
        p_thesis, p_mf = P.pack(thesis), P.pack(mf)
    n = 20_000
    fz, lam, alpha, camber = tire_inputs(n)
    sample = thesis.with_changes(tire={"model": "mf61", "file": str(SAMPLE)})
    p_sample = P.pack(sample)
    if args.terms:
        _term_profile(p_thesis, p_sample, fz, lam, alpha, camber, args.repeat)
        return
    loops = {}
    for suffix, thesis_batch, dispatch_batch in (
        ("", _thesis_batch, _dispatch_batch),
        ("_default_flags", _thesis_batch_default, _dispatch_batch_default),
    ):
        loops["thesis" + suffix] = lambda f=thesis_batch: f(p_thesis, fz, lam, alpha, camber)
        loops["mf" + suffix] = lambda f=dispatch_batch: f(p_mf, fz, lam, alpha, camber)
        loops["sample" + suffix] = lambda f=dispatch_batch: f(p_sample, fz, lam, alpha, camber)
        loops["dispatch_thesis" + suffix] = lambda f=dispatch_batch: f(p_thesis, fz, lam, alpha, camber)
    tires = _fastest_interleaved_ns(loops, n, args.repeat)

    man = M.fishhook(0.5)
    out = {}
    for suffix in ("", "_default_flags"):
        t_thesis = tires["thesis" + suffix]
        out["thesis_tire_ns" + suffix] = t_thesis
        out["thesis_tire_through_dispatch_ns" + suffix] = tires["dispatch_thesis" + suffix]
        out["mf61_tire_ns" + suffix] = tires["mf" + suffix]
        out["tire_cost_ratio" + suffix] = tires["mf" + suffix] / t_thesis
        out["mf61_every_term_tire_ns" + suffix] = tires["sample" + suffix]
        out["every_term_cost_ratio" + suffix] = tires["sample" + suffix] / t_thesis
    for label, v, p in (
        ("thesis", thesis, p_thesis),
        ("mf61", mf, p_mf),
        ("mf61_every_term", sample, p_sample),
    ):
        x = FC.initial_state(v, 80 * KMH, p)
        x[FC.YAW_RATE] = 0.3
        x[FC.ROLL] = 0.05
        rhs_args = rhs_arguments(p, Road.flat(), man, 80 * KMH)
        aux = np.zeros(FC.N_AUX)
        dx = np.zeros(FC.N_STATES)
        m = 20_000
        out[f"{label}_rhs_us"] = (
            _fastest_ns(
                lambda m=m, x=x, a=rhs_args, aux=aux, dx=dx: _rhs_batch(m, x, a, aux, dx), m, args.repeat
            )
            / 1000.0
        )
    out["rhs_cost_ratio"] = out["mf61_rhs_us"] / out["thesis_rhs_us"]
    out["every_term_rhs_cost_ratio"] = out["mf61_every_term_rhs_us"] / out["thesis_rhs_us"]
    if args.json:
        print(json.dumps(out))
        return
    for k, v in out.items():
        print(f"{k:34s} {v:.4g}")


if __name__ == "__main__":
    main()
