"""The three regimes of equation (1) (formulations/conventions.md §3), as objects: what each
needs and what its eigenvalue means, so that no module branches on a regime's name.

| regime          | M | C | problem                 | eigenvalue | growth rate |
|-----------------|---|---|-------------------------|------------|-------------|
| "elastic"       | ✓ |   | (λ²M + K)v = w          | μ = λ²     | √μ          |
| "viscous"       |   | ✓ | (λC + K)v = w           | λ          | λ           |
| "visco-elastic" | ✓ | ✓ | (λ²M + λC + K)v = w     | λ          | λ           |
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .._errors import InputError


@dataclass(frozen=True)
class Regime:
    """A regime: whether inertia (the mass matrix) and viscosity (the dashpots) enter.

    Attributes
    ----------
    name : str
        "elastic", "viscous" or "visco-elastic".
    inertia : bool
        The mass matrix enters (λ²M).
    viscosity : bool
        The dashpots enter (λC).
    """
    name: str
    inertia: bool
    viscosity: bool

    def __str__(self) -> str:
        return self.name

    @property
    def quadratic(self) -> bool:
        """Inertia and viscosity: a quadratic eigenproblem (its canonical form is the 2n
        linearization)."""
        return self.inertia and self.viscosity

    @property
    def squared(self) -> bool:
        """The canonical eigenvalue is μ = λ² (inertia alone)."""
        return self.inertia and not self.viscosity

    @property
    def first_order(self) -> bool:
        """No inertia: the time evolution is first order (no velocity state)."""
        return not self.inertia

    @property
    def eigenvalue(self) -> str:
        """What the canonical eigenvalue is, for labels: "μ = λ²" or "λ"."""
        return "μ = λ²" if self.squared else "λ"

    def growth_rate(self, lam: float) -> float:
        """The physical growth rate of a canonical eigenvalue: √μ when it is μ = λ², else λ.

        Parameters
        ----------
        lam : float
            The canonical eigenvalue (λ, or μ = λ² in the elastic regime).

        Returns
        -------
        float
            The growth rate λ (an inverse time); NaN where there is no growth (a negative
            eigenvalue).
        """
        lam = float(lam)
        if not lam >= 0:
            return math.nan
        return math.sqrt(lam) if self.squared else lam


ELASTIC = Regime("elastic", inertia=True, viscosity=False)
VISCOUS = Regime("viscous", inertia=False, viscosity=True)
VISCO_ELASTIC = Regime("visco-elastic", inertia=True, viscosity=True)
#: the regimes by name, in the order of the table
REGIMES = {r.name: r for r in (ELASTIC, VISCOUS, VISCO_ELASTIC)}


def regime(value: str | Regime) -> Regime:
    """The Regime of a name (or the Regime itself); InputError naming the choices otherwise.

    Parameters
    ----------
    value : str or Regime
        A name in REGIMES, or a Regime.

    Returns
    -------
    Regime
        The regime.

    Raises
    ------
    InputError
        An unknown name.
    """

    if isinstance(value, Regime):
        return value
    if value not in REGIMES:
        raise InputError(f"unknown regime {value!r}: choose one of {', '.join(REGIMES)}.")
    return REGIMES[value]
