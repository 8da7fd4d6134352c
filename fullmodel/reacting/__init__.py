"""Reacting gas for the full model: operator splitting of transport and cell chemistry.

- `split`: Lie and Strang steps of two operators (pure functions of a state and a step);
- `plug_flow`: a 1D column at constant mass flux (upwind transport + `toolkit.gas_kinetics`
  chemistry) that verifies the splitting against Cantera's Lagrangian plug-flow reactor;
- `gas_step`: the Table 6.2 chemistry split around the fluid solver's step of an ideal-gas phase;
- `mixture_viscosity`: closures giving that gas its mixture viscosity and conductivity per cell from (T, Y).
"""
