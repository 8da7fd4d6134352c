"""Compare two wax-layer time series (solid wax, probe pressure, melting times)."""
import sys, numpy as np, pandas as pd
ref, new = (pd.read_csv(p) for p in sys.argv[1:3])
m = ref.merge(new, on="t_s", suffixes=("_ref", "_new"))
w0 = m["solid_mass_wax_kg_ref"].iloc[0]
dw = (m["solid_mass_wax_kg_new"] - m["solid_mass_wax_kg_ref"]).abs()
rel_val = dw / m["solid_mass_wax_kg_ref"].where(m["solid_mass_wax_kg_ref"] > 0)
dp = ((m["p_probe_Pa_new"] - m["p_probe_Pa_ref"]).abs() / m["p_probe_Pa_ref"].abs()).iloc[1:]
print(f"outputs compared: {len(m)} (t = {m.t_s.min():g}..{m.t_s.max():g} s)")
print(f"solid wax: max |diff| {dw.max()*1e3:.3f} g = {dw.max()/w0*100:.4f} % of the initial {w0:.4f} kg; "
      f"max relative to the value at that output {rel_val.max()*100:.4f} % (at t = {m.t_s[rel_val.idxmax()]:g} s)")
print(f"probe pressure: max relative diff {dp.max()*100:.4f} % (at t = {m.t_s[dp.idxmax()]:g} s)")
def t_at(df, frac):
    w = df["solid_mass_wax_kg"].to_numpy(); t = df["t_s"].to_numpy(); target = w[0] * (1 - frac)
    i = np.flatnonzero(w <= target)
    if not i.size: return np.nan
    i = i[0]; return t[i-1] + (target - w[i-1]) / (w[i] - w[i-1]) * (t[i] - t[i-1])
for f in (0.1, 0.25, 0.5, 0.7):
    print(f"{int(f*100)} % melted: ref {t_at(ref, f):.1f} s, new {t_at(new, f):.1f} s, diff {t_at(new, f)-t_at(ref, f):+.2f} s")
for c in ("wall_fluid_s", "wall_dem_s", "outer_iterations"):
    if c in ref and c in new:
        print(c, "ref", ref[c].iloc[-1] if c != "outer_iterations" else ref[c].sum(), "new", new[c].iloc[-1] if c != "outer_iterations" else new[c].sum())
