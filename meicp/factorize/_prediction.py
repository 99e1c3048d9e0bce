"""What a back-end's symbolic analysis says of a factorisation before it starts
(:class:`Prediction`), and the analysis ready for its numerical factorisation (:class:`Analysis`);
meicp.factorize._core uses them (the module docstring there).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Prediction:
    """What a back-end's symbolic analysis says a factorisation will cost, before it starts."""
    backend: str            # the back-end's title
    n: int
    entries: int            # entries of the factor(s)
    flops: float            # floating-point operations of the numerical factorisation
    seconds: float          # at the speed measured so far (``Factor.cost`` × speed)
    how: str                # where the figures come from

    def __str__(self) -> str:
        return (f"{self.backend}, {self.how}: {self.entries:.3g} factor entries, "
                f"{self.flops:.3g} flops")


class Analysis:
    """A symbolic analysis, ready for its numerical factorisation: ``prediction`` (None when the
    back-end cannot predict) and :meth:`factor`, which does the rest of the work (the analysis
    is not repeated)."""

    def __init__(self, cls: Any, M: Any, kind: str,
                 prediction: Prediction | None = None, state: Any = None) -> None:
        self.cls, self.M, self.kind, self.prediction, self.state = cls, M, kind, prediction, state

    def factor(self) -> Any:
        factor = self.cls._from_analysis(self)
        factor.prediction = self.prediction
        return factor
