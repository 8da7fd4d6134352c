"""The moving-bed full column (`gasifier_full_vs_1d_moving.py`'s set-up) with the parcels of the main-tuyere
cell on the 1D's superficial speed (``--speed 1d``: the tuyere gas entering the cell over rho A, for their
heat and char film transfer alone) or on the full model's own (``--speed full``), run for ``--t-end`` of
solids' time at ``--solids-time-factor``. Records every 5 s of solids' time the bed surface, the gas of
cells 0 and 1 (as the moving-bed benchmark: after the step) and the exit gas; writes OUT.json (means of the
last two 500 s windows and the particles of cells 0-2) and OUT_history.csv.

Usage::

    python benchmarks/gasifier_full_vs_1d_tuyere_speed.py --shaft SHAFT.pkl --speed 1d --solids-time-factor 200
"""
from __future__ import annotations

import argparse
import copy
import json
import pickle
import time
from pathlib import Path

import numpy as np

from cdmelt.fullmodel.gasifier.bed import ReactingBed
from cdmelt.fullmodel.gasifier.from_reduced import column_from_shaft
from cdmelt.fullmodel.gasifier.run import exit_gas
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.gasmix import SPECIES

COLUMNS = ["t_solids_s", "bed_surface_m", "T_cell0_K", "T_cell1_K", "T_exit_K"] + [f"X_{s}" for s in SPECIES]


def with_reduced_speed(bed: ReactingBed) -> None:
    """The parcels of cell 0 take their transfer on U = (tuyere gas into cell 0) / (rho_0 A), as the 1D's cohorts."""
    parts, transfer = bed.parts, bed.transfer
    A = parts.grid.h[0] * parts.grid.h[1]
    m_in = sum(s.mass_rate_kg_s for s in parts.gas_sources if s.cells.ravel()[0])

    def reduced_speed(p, fa):
        sel = np.asarray(bed.kernel.matrix(p.x).tocsr()[:, 0].todense()).ravel() > 0
        fa = copy.copy(fa)
        fa.u_m_s = fa.u_m_s.copy()
        fa.u_m_s[sel] = p.v[sel]
        fa.u_m_s[sel, 2] += m_in / (float(parts.state.fields[0].rho_kg_m3.ravel()[0]) * A) / fa.alpha_f[sel]
        return transfer(p, fa)

    bed.transfer = reduced_speed


def census(bed: ReactingBed, cells: int = 3) -> dict:
    p, S = bed.particles, bed.law_state_array()
    W = bed.kernel.matrix(p.x).tocsr()
    out = {}
    for i in range(cells):
        sel = np.asarray(W[:, i].todense()).ravel() > 0
        for c, name in enumerate(("msw", "coal", "slag")):
            m = sel & (p.cls == c)
            n = p.n_p[m]
            out[f"cell{i}_{name}"] = {"count": float(n.sum()), "char_kg": float((n * S[m, pl.CHAR]).sum()),
                                      "ash_kg": float((n * S[m, pl.ASH]).sum()),
                                      "T_K": float((n * S[m, pl.STATE_T_K]).sum() / n.sum()) if n.sum() else None}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shaft", default="/tmp/shaft_1m.pkl", help="a pickled steady 1D Shaft")
    ap.add_argument("--speed", choices=("full", "1d"), default="1d")
    ap.add_argument("--solids-time-factor", type=float, default=200.0)
    ap.add_argument("--t-end", type=float, default=2000.0)
    ap.add_argument("--out", type=Path, default=Path("gasifier_full_vs_1d_tuyere_speed"))
    args = ap.parse_args(argv)
    with open(args.shaft, "rb") as fh:
        sh = pickle.load(fh)
    parts, _info = column_from_shaft(sh, dt_s=0.01, moving=True, solids_time_factor=args.solids_time_factor)
    bed = ReactingBed(parts)
    if args.speed == "1d":
        with_reduced_speed(bed)
    rows, nxt, t0 = [], 0.0, time.perf_counter()
    while bed.solids_time_s < args.t_end:
        bed.step()
        if bed.solids_time_s + 1e-9 >= nxt:
            T_exit, X_exit = exit_gas(bed)
            T = parts.state.fields[0].T_K.ravel()
            rows.append([bed.solids_time_s, parts.engine.bed_surface_m, float(T[0]), float(T[1]), T_exit]
                        + [float(x) for x in X_exit])
            nxt += 5.0
    a = np.array(rows)
    last = a[:, 0] > a[-1, 0] - 500.0
    before = (a[:, 0] > a[-1, 0] - 1000.0) & ~last
    result = {"speed": args.speed, "solids_time_factor": args.solids_time_factor, "t_end": args.t_end,
              "wall_s": time.perf_counter() - t0, "reduced_T_cell0_K": float(sh.gas.T_out_K[0]),
              "mean_last_500s": dict(zip(COLUMNS, a[last].mean(axis=0).tolist())),
              "mean_500s_before": dict(zip(COLUMNS, a[before].mean(axis=0).tolist())), "particles": census(bed)}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(args.out.with_name(args.out.name + "_history.csv"), a, delimiter=",", header=",".join(COLUMNS),
               comments="", fmt="%.6g")
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=1))
    print(json.dumps({k: result[k] for k in ("speed", "solids_time_factor", "mean_last_500s", "wall_s")}))


if __name__ == "__main__":
    main()
