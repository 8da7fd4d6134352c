"""Side by side: the gas balance of the bottom cells in the 1D gasifier's steady state and in the full
model's one-cell column built from it (`fullmodel.gasifier.from_reduced`), on the same particles.

The full column is stepped ``--steps`` fluid steps of 0.01 s at S = 1 from the 1D state, so its gas reaches
its own steady state on the 1D's particles (which move by 0.01 s of solids' time a step: the same bed).
Twice: as it is, and with the heat and char film transfer of the parcels in the main-tuyere cell taken on
the 1D's superficial speed there (the gas entering the cell, the tuyere gas, over rho A: `reduced.gasifier1d.cell`)
instead of the full model's (alpha_g |u_g - v| with u_g the mean of the cell's two face velocities, the
bottom one a wall).

Per cell and model [kW unless stated]: the char's O2 uptake and carbon gasified [mol/s] from the species
flows in and out; the heat of those reactions at 298.15 K (chemical enthalpy in less out, formation
basis of the ideal-gas thermo); the gas's sensible gain (out less in); the particles' convective heat
h A (T_p - T_g); the wall loss; the liquid's heat; the superficial speed, h A and T the particles see.
The full model's gas is taken as the fluid step leaves it (the gas that flows out of the cell), before
the parcels' products of the step are added (their heat follows at the next step).

Usage::

    python benchmarks/gasifier_tuyere_cell_balance.py [--shaft /tmp/shaft_1m.pkl] [--cells 3] [--steps 60]
"""
from __future__ import annotations

import argparse
import copy
import pickle

import numpy as np

import cdmelt.fullmodel.gasifier.bed as bedmod
from cdmelt.fullmodel.gasifier.bed import ReactingBed
from cdmelt.fullmodel.gasifier.from_reduced import column_from_shaft
from cdmelt.reduced.gasifier1d import gas as gasmod
from cdmelt.reduced.gasifier1d.gas import PROP_CP, PROP_K, PROP_MU, PROP_RHO, PROP_U
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.bed_transfer import packed_bed_transfer_nb
from cdmelt.toolkit.gasmix import SPECIES

T_REF_K = 298.15
C_ATOMS = np.array([{"CO2": 1, "CO": 1, "CH4": 1, "C6H6": 6}.get(s, 0) for s in SPECIES], float)
O2 = SPECIES.index("O2")


def enthalpies_W(F_kg_s, T_K) -> tuple[float, float]:
    """(chemical at T_REF_K, sensible from T_REF_K to T) enthalpy flows [W] of species flows F [kg/s]."""
    g = gasmod.solution()
    p = 101325.0
    g.TP = T_REF_K, p
    h_ref = g.partial_molar_enthalpies / g.molecular_weights
    g.TP = T_K, p
    h_T = g.partial_molar_enthalpies / g.molecular_weights
    return float(F_kg_s @ h_ref), float(F_kg_s @ (h_T - h_ref))


def reaction_terms(F_in, T_in_K, F_out, T_out_K) -> dict:
    M = gasmod.molar_masses()
    chem_in, sens_in = enthalpies_W(F_in, T_in_K)
    chem_out, sens_out = enthalpies_W(F_out, T_out_K)
    return {"O2 taken [mol/s]": 1e3 * float((F_in[O2] - F_out[O2]) / M[O2]),
            "carbon gasified [mol/s]": 1e3 * float(((F_out - F_in) / M) @ C_ATOMS),
            "reaction heat at 298 K": (chem_in - chem_out) / 1e3, "gas sensible gain": (sens_out - sens_in) / 1e3}


def reduced_cell(sh, i: int) -> dict:
    """The 1D cell i: its reactions from its flows, and the heat its particles exchange by convection."""
    g, prm = sh.gas, sh.params
    F_in = sh.inj_F[i] + (g.mass_flow_kg_s[i - 1] if i > 0 else 0.0)
    H_in = sh.inj_H[i] + (g.enthalpy_flow_W[i - 1] if i > 0 else 0.0)
    T_in = gasmod.set_HP(gasmod.solution(), H_in / F_in.sum(), F_in, prm.pressure_Pa, i)
    out = reaction_terms(F_in, T_in, g.mass_flow_kg_s[i], float(g.T_out_K[i]))
    spread, _s, _b = sh.column.spread(sh.grid, prm.bed_voidage)
    T, U = float(g.T_K[i]), float(g.props[i, PROP_U])
    rho, mu, k, cp = (float(g.props[i, c]) for c in (PROP_RHO, PROP_MU, PROP_K, PROP_CP))
    conv = hA = TpA = 0.0
    for q in np.flatnonzero(spread.cell == i):
        layer, w = int(spread.layer[q]), float(spread.weight[q])
        for c in range(3):
            N = float(sh.column.counts[layer, c]) * w
            s = sh.column.states[c][layer]
            if N <= 0.0 or s[:pl.N_MASSES].sum() <= 0.0:
                continue
            h, _f, a = packed_bed_transfer_nb(sh.data, sh.classes[c], s, T, rho, mu, k, cp, U, g.diff_m2_s[i],
                                              prm.film_diffusion)
            conv += N * h * a * (s[pl.STATE_T_K] - T)
            hA += N * h * a
            TpA += N * h * a * s[pl.STATE_T_K]
    out.update({"convective h A (T_p - T_g)": conv / 1e3, "wall loss": float(g.wall_loss_W[i]) / 1e3,
                "liquid takes": float(sh.liquid.heat_from_gas_W[i]) / 1e3, "T the particles see [K]": T,
                "T leaving [K]": float(g.T_out_K[i]), "U superficial [m/s]": U, "h A [W/K]": hA,
                "h A-mean T_p [K]": TpA / hA if hA > 0 else float("nan")})
    return out


def run_full(sh, steps: int, cells: int, speed: str, solids_s: float = 0.0, factor: float = 1000.0):
    """The full column's cells (mean over the last 10 steps of ``steps`` at S = 1), after ``solids_s`` of
    solids' time at S = ``factor`` from the 1D state (0: on the 1D's particles); ``speed`` 'full' (as the
    model takes it) or '1d' (the main-tuyere cell's parcels on the 1D's superficial speed, in both parts).
    Returns the cells' terms and the census of their particles."""
    parts, _info = column_from_shaft(sh, dt_s=0.01, moving=True, solids_time_factor=factor if solids_s else 1.0)
    bed = ReactingBed(parts)
    g = parts.grid
    A = g.h[0] * g.h[1]
    m_in0 = sum(s.mass_rate_kg_s for s in parts.gas_sources if s.cells.ravel()[0])
    captured = {}
    transfer = bed.transfer

    def transfer_probe(p, fa):
        sel = np.asarray(bed.kernel.matrix(p.x).tocsr()[:, 0].todense()).ravel() > 0
        if speed == "1d":
            fa = copy.copy(fa)
            fa.u_m_s = fa.u_m_s.copy()
            U = m_in0 / (float(parts.state.fields[0].rho_kg_m3.ravel()[0]) * A)
            fa.u_m_s[sel] = p.v[sel]
            fa.u_m_s[sel, 2] += U / fa.alpha_f[sel]
        G, film = transfer(p, fa)
        captured.update(G=G.copy(), Tp=p.T_K.copy(), x=p.x.copy(),
                        slip=fa.alpha_f * np.linalg.norm(fa.u_m_s - p.v, axis=1))
        return G, film

    bed.transfer = transfer_probe
    apply = bedmod.apply_to_gas

    def apply_probe(grid, st, exchange):
        f = st.fields[0]
        captured.update(T=f.T_K.ravel().copy(), Y=f.Y.reshape(f.Y.shape[0], -1).copy())
        apply(grid, st, exchange)

    while bed.solids_time_s < solids_s - 1e-9:
        bed.step()
    parts.solids_time_factor = 1.0
    bedmod.apply_to_gas = apply_probe
    rows = []
    try:
        for n in range(steps):
            bed.step()
            if n < steps - 10:
                continue
            st = parts.state
            f = st.fields[0]
            Fz = f.mass_flux_kg_s[2].ravel()
            k = bed.kernel
            T, Y = captured["T"], captured["Y"]      # the fluid step's gas (before the parcels' products)
            Tp_cell = k.sample(captured["x"], T.reshape(g.shape))
            conv = k.deposit(captured["x"], captured["G"] * (captured["Tp"] - Tp_cell)).ravel()
            GA = k.deposit(captured["x"], captured["G"]).ravel()
            GT = k.deposit(captured["x"], captured["G"] * captured["Tp"]).ravel()
            GU = k.deposit(captured["x"], captured["G"] * captured["slip"]).ravel()
            H_l = parts.solver.pairs[0].heat_H(st).ravel() if bed.three else np.zeros(g.shape).ravel()
            T_l = st.temperature_K(1).ravel() if bed.three else T
            a_l = st.fields[1].alpha.ravel() if bed.three else np.zeros_like(T)
            row = []
            for i in range(cells):
                F_in = sum(s.mass_rate_kg_s * np.array([s.mass_fractions.get(n, 0.0) for n in SPECIES])
                           / np.count_nonzero(s.cells) for s in parts.gas_sources if s.cells.ravel()[i])
                F_in = np.zeros(len(SPECIES)) + F_in
                T_in = parts.gas_sources[0].T_K
                if i > 0:       # the tuyere gas and the gas from below, mixed
                    F_below = Fz[i] * Y[:, i - 1]
                    H = sum(enthalpies_W(F_below, T[i - 1])) + sum(enthalpies_W(F_in, T_in))
                    F_in = F_in + F_below
                    T_in = gasmod.set_HP(gasmod.solution(), H / F_in.sum(), F_in, 101325.0, i)
                r = reaction_terms(F_in, T_in, Fz[i + 1] * Y[:, i], T[i])
                wall = parts.wall_loss.U_W_m2K * bed.wall_area_m2.ravel()[i] * (T[i] - parts.wall_loss.T_ambient_K)
                r.update({"convective h A (T_p - T_g)": conv[i] / 1e3, "wall loss": wall / 1e3,
                          "liquid takes": float(H_l[i] * (T[i] - T_l[i]) * g.cell_volume_m3 if a_l[i] > 0 else 0.0) / 1e3,
                          "T the particles see [K]": T[i], "T leaving [K]": T[i],
                          "U superficial [m/s]": GU[i] / GA[i] if GA[i] > 0 else np.nan, "h A [W/K]": GA[i],
                          "h A-mean T_p [K]": GT[i] / GA[i] if GA[i] > 0 else np.nan})
                row.append(r)
            rows.append(row)
    finally:
        bedmod.apply_to_gas = apply
    last = rows
    return ([{key: float(np.mean([r[i][key] for r in last])) for key in last[0][i]} for i in range(cells)],
            census(bed, cells))


def census(bed: ReactingBed, cells: int) -> list[dict]:
    """Per cell and class: particle count, char and ash [kg], count-mean T [K] of the full column."""
    p, S = bed.particles, bed.law_state_array()
    W = bed.kernel.matrix(p.x).tocsr()
    out = []
    for i in range(cells):
        sel = np.asarray(W[:, i].todense()).ravel() > 0
        row = {}
        for c, name in enumerate(("msw", "coal", "slag")):
            m = sel & (p.cls == c)
            n = p.n_p[m]
            row[name] = (float(n.sum()), float((n * S[m, pl.CHAR]).sum()), float((n * S[m, pl.ASH]).sum()),
                         float((n * S[m, pl.STATE_T_K]).sum() / n.sum()) if n.sum() > 0 else float("nan"))
        out.append(row)
    return out


def reduced_census(sh, cells: int) -> list[dict]:
    spread, _s, _b = sh.column.spread(sh.grid, sh.params.bed_voidage)
    out = []
    for i in range(cells):
        row = {}
        for c, name in enumerate(("msw", "coal", "slag")):
            N = T = ch = ash = 0.0
            for q in np.flatnonzero(spread.cell == i):
                n = float(sh.column.counts[int(spread.layer[q]), c]) * float(spread.weight[q])
                s = sh.column.states[c][int(spread.layer[q])]
                if n > 0 and s[:pl.N_MASSES].sum() > 0:
                    N, T, ch, ash = N + n, T + n * s[pl.STATE_T_K], ch + n * s[pl.CHAR], ash + n * s[pl.ASH]
            row[name] = (N, ch, ash, T / N if N > 0 else float("nan"))
        out.append(row)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shaft", default="/tmp/shaft_1m.pkl", help="a pickled steady 1D Shaft")
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--cells", type=int, default=3)
    ap.add_argument("--solids-s", type=float, default=0.0,
                    help="solids' time [s] the full column runs at --solids-time-factor before the balance (0: none)")
    ap.add_argument("--solids-time-factor", type=float, default=1000.0)
    args = ap.parse_args(argv)
    with open(args.shaft, "rb") as fh:
        sh = pickle.load(fh)
    full, c_full = run_full(sh, args.steps, args.cells, "full", args.solids_s, args.solids_time_factor)
    matched, c_matched = run_full(sh, args.steps, args.cells, "1d", args.solids_s, args.solids_time_factor)
    c_red = reduced_census(sh, args.cells)
    where = (f"after {args.solids_s:g} s of solids' time at S = {args.solids_time_factor:g}" if args.solids_s
             else "on the 1D's particles")
    for i in range(args.cells):
        red = reduced_cell(sh, i)
        print(f"\ncell {i} ({sh.grid.z_lo_m[i]:.3f}-{sh.grid.z_hi_m[i]:.3f} m; kW unless stated; full {where})")
        print(f"| {'term':34s} | {'1D':>9s} | {'full':>9s} | {'full, 1D speed':>14s} |")
        print(f"|{'-' * 36}|{'-' * 11}|{'-' * 11}|{'-' * 16}|")
        for key in red:
            print(f"| {key:34s} | {red[key]:9.3f} | {full[i][key]:9.3f} | {matched[i][key]:14.3f} |")
        for name in ("msw", "coal", "slag"):
            cells = [f"{n:7.0f} / {ch:6.2f} / {a:6.2f} / {T:6.0f}" for n, ch, a, T in
                     (c[i][name] for c in (c_red, c_full, c_matched))]
            print(f"| {name + ': count / char kg / ash kg / T':34s} | " + " | ".join(cells) + " |")
    return full, matched


if __name__ == "__main__":
    main()
