"""Reduced 1D shaft gasifier: counter-current moving bed, transient and steady state.

Modules: :mod:`.params` (inputs; assumptions marked ASSUMED), :mod:`.grid` (axial cells), :mod:`.column`
(layers of particle cohorts), :mod:`.cohorts` (numba particle-law steps), :mod:`.cell` (a cell's gas
solved with its cohorts), :mod:`.gas` (tuyeres, properties, Table 6.2 kinetics), :mod:`.liquid` (slag
hold-up and tap), :mod:`.conduction` (bed conduction), :mod:`.ledger` (balances), :mod:`.transient`
(the time step), :mod:`.model` (steady state by marching), :mod:`.life` and :mod:`.steady` (a start
for that march), :mod:`.run` (scene entry point, results folder). Model notes: ``docs/notes/gasifier1d.md``.
"""

from cdmelt.reduced.gasifier1d.params import GasifierParams, params_from_scene
from cdmelt.reduced.gasifier1d.model import SteadyState, run_to_steady, solve_steady, starting_shaft
from cdmelt.reduced.gasifier1d.transient import Shaft

__all__ = ["GasifierParams", "params_from_scene", "SteadyState", "run_to_steady", "solve_steady", "starting_shaft",
           "Shaft"]
