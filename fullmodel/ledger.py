"""Mass and energy ledger of a run: what is stored, what crossed the boundary, the closure error.

Every step records what is stored (per account: fluid phases, particles,
latent heat, ...) at the end of the step and what crossed the system boundary
during it (inflow, outflow, sources; positive into the system). The closure
error is

    (stored_end - stored_start) - sum(flows)

relative to the largest of the stored amounts and the summed magnitudes of
the flows. Which sources are external depends on the accounts: with the
particles in the ledger, the melt is internal and is not a flow.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from cdmelt.toolkit.errors import ConfigError

QUANTITIES = ("mass_kg", "energy_J")


@dataclass
class Ledger:
    """Running mass and energy balance.

    Start with `open` (the stored amounts at t = 0), then call `record` after every step.
    """

    stores: dict[str, dict[str, float]] = field(default_factory=dict)
    initial: dict[str, float] = field(default_factory=dict)
    flows: dict[str, dict[str, float]] = field(default_factory=dict)
    steps: int = 0
    quantities: tuple[str, ...] = QUANTITIES
    """What the ledger balances (a reacting run adds its elements, e.g. 'C_kmol')."""

    def open(self, stores: dict[str, dict[str, float]]):
        """Stored amounts at the start: ``{account: {'mass_kg': .., 'energy_J': ..}}``."""
        self.stores = {k: dict(v) for k, v in stores.items()}
        self.initial = {q: sum(stores[k].get(q, 0.0) for k in sorted(stores)) for q in self.quantities}

    def record(self, stores: dict[str, dict[str, float]], flows: dict[str, dict[str, float]]):
        """Stored amounts after a step, and the flows integrated over it (into the system positive)."""
        if not self.initial:
            raise ConfigError("ledger: call open() with the initial stores before record()")
        self.stores = {k: dict(v) for k, v in stores.items()}
        for name, amounts in flows.items():
            acc = self.flows.setdefault(name, {q: 0.0 for q in self.quantities})
            acc["gross"] = acc.get("gross", {q: 0.0 for q in self.quantities})
            for q in self.quantities:
                acc[q] += amounts.get(q, 0.0)
                acc["gross"][q] += abs(amounts.get(q, 0.0))
        self.steps += 1

    def stored(self, quantity: str) -> float:
        """The stores' total of ``quantity``, summed in the accounts' name order (so that a ledger restored
        from a checkpoint, whose accounts come back sorted, sums to the same bits)."""
        return sum(self.stores[k].get(quantity, 0.0) for k in sorted(self.stores))

    def closure(self, quantity: str) -> dict[str, float]:
        """Absolute and relative closure error of one of ``quantities`` ('mass_kg', 'energy_J', ...)."""
        if quantity not in self.quantities:
            raise ConfigError(f"ledger quantity = {quantity!r}; allowed: {self.quantities}")
        change = self.stored(quantity) - self.initial[quantity]
        net = sum(self.flows[k][quantity] for k in sorted(self.flows))
        gross = sum(self.flows[k]["gross"][quantity] for k in sorted(self.flows))
        scale = max(abs(self.initial[quantity]), abs(self.stored(quantity)), gross, 1e-300)
        error = change - net
        return {"change": change, "net_flows": net, "error": error, "relative_error": abs(error) / scale}

    def summary(self) -> dict:
        """For summary.json: closure per quantity, the flows and the stores."""
        return {"steps": self.steps,
                "closure": {q: self.closure(q) for q in self.quantities},
                "flows": {k: {q: v[q] for q in self.quantities} for k, v in self.flows.items()},
                "stored": self.stores}


def fluid_step_flows(report) -> dict[str, dict[str, float]]:
    """Ledger flows of a fluid `StepReport`: inflow, outflow (negative) and the coupling's sources."""
    return {"inflow": {"mass_kg": report.mass_in_kg, "energy_J": report.energy_in_J},
            "outflow": {"mass_kg": -report.mass_out_kg, "energy_J": -report.energy_out_J},
            "sources": {"mass_kg": report.mass_source_kg, "energy_J": report.energy_source_J}}
