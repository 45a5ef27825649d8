"""Closed-loop simulation: plants (the truth models), the simulator loop, scenarios."""

from ffct.simulation.closed_chain import ClosedChainPlant
from ffct.simulation.plant import FreeFloatingPlant, Plant

__all__ = ["ClosedChainPlant", "FreeFloatingPlant", "Plant"]
