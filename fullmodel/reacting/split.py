"""Operator splitting of a reacting flow into transport and chemistry sub-steps.

Each operator is a pure function ``op(state, dt) -> state``. Lie splitting
(first order in dt) applies transport then chemistry over the full step;
Strang splitting (second order) applies chemistry over dt/2, transport over
dt, chemistry over dt/2. Both end on chemistry, the stiff operator: a step
that ended on transport would hand on the unreacted gas it just brought in
(O2 at a cell fed with air, say), an O(dt) error whatever the order (the
order reduction of Strang splitting with stiff sources; Sportisse, J.
Comput. Phys. 161 (2000) 140). The
splitting error is that of the operators' commutator: zero when they
commute (e.g. exact advection of a homogeneous reacting gas), O(dt) (Lie) or
O(dt^2) (Strang) per unit time otherwise, provided each sub-step is at least
that accurate (a first-order-in-time transport makes Strang first order).

Example::

    state = strang_step(state, dt, transport, chemistry)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from cdmelt.toolkit.errors import ConfigError

State = TypeVar("State")
Operator = Callable[[State, float], State]

SPLITTINGS = ("lie", "strang")
"""Names accepted by :func:`split_step`."""
SPLITTING_ORDER = {"lie": 1, "strang": 2}
"""Formal order in dt of each splitting."""


def lie_step(state: State, dt: float, transport: Operator, chemistry: Operator) -> State:
    """One Lie (Godunov) step: transport over dt, then chemistry over dt. First order."""
    return chemistry(transport(state, dt), dt)


def strang_step(state: State, dt: float, transport: Operator, chemistry: Operator) -> State:
    """One Strang step: chemistry dt/2, transport dt, chemistry dt/2. Second order."""
    half = 0.5 * dt
    return chemistry(transport(chemistry(state, half), dt), half)


def split_step(splitting: str, state: State, dt: float, transport: Operator, chemistry: Operator) -> State:
    """The step of the named splitting (``SPLITTINGS``); ConfigError for another name or dt <= 0."""
    if not dt > 0.0:
        raise ConfigError(f"splitting step dt = {dt} s, must be > 0")
    if splitting == "lie":
        return lie_step(state, dt, transport, chemistry)
    if splitting == "strang":
        return strang_step(state, dt, transport, chemistry)
    raise ConfigError(f"splitting = {splitting!r}; choose from {SPLITTINGS}")
