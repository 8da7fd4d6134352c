"""Reduced 1D shaft gasifier (issue 9): counter-current moving bed, transient and steady state.

Modules: :mod:`.params` (the assumptions the thesis does not state, marked
ASSUMED), :mod:`.grid` (axial cells of the shaft), :mod:`.column` (the layers
of particle cohorts resting on the main-tuyere level), :mod:`.cohorts`
(numba: one time step of the toolkit particle laws for the cohorts of a
cell), :mod:`.cell` (a cell's gas coupled implicitly with its cohorts),
:mod:`.gas` (tuyeres, properties, Table 6.2 homogeneous kinetics),
:mod:`.liquid` (molten slag percolating to the tap), :mod:`.conduction`
(radiation and conduction through the solid bed between cells), :mod:`.ledger`
(element and energy balances with accumulation), :mod:`.transient` (the time
step), :mod:`.model` (steady state: the transient marched until nothing accumulates),
:mod:`.life` (numba: a feed layer's life through a frozen gas field),
:mod:`.steady` (steady sweeps, a start for that march), :mod:`.run` (scene
entry point and results folder).
"""

from reduced.gasifier1d.params import GasifierParams, params_from_scene
from reduced.gasifier1d.model import SteadyState, run_to_steady, solve_steady, starting_shaft
from reduced.gasifier1d.transient import Shaft

__all__ = ["GasifierParams", "params_from_scene", "SteadyState", "run_to_steady", "solve_steady", "starting_shaft",
           "Shaft"]
