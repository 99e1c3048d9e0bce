"""What a back-end's symbolic analysis says of a factorisation before it starts
(:class:`Prediction`), and the analysis ready for its numerical factorisation (:class:`Analysis`);
meicp.factorize._core uses them (the module docstring there).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Prediction:
    """What a back-end's symbolic analysis says a factorisation will cost, before it starts.

    Attributes
    ----------
    backend : str
        The back-end's title.
    n : int
        The matrix's order.
    entries : int
        Entries of the factor(s).
    flops : float
        Floating-point operations of the numerical factorisation.
    seconds : float
        Predicted seconds, at the speed measured so far (``Factor.cost`` × speed).
    how : str
        Where the figures come from.
    """
    backend: str
    n: int
    entries: int
    flops: float
    seconds: float
    how: str

    def __str__(self) -> str:
        return (f"{self.backend}, {self.how}: {self.entries:.3g} factor entries, "
                f"{self.flops:.3g} flops")


class Analysis:
    """A symbolic analysis, ready for its numerical factorisation.

    Made by a back-end's ``Factor.analyse``; :meth:`factor` does the rest of the work (the
    analysis is not repeated).

    Parameters
    ----------
    cls : type of meicp.factorize.Factor
        The back-end that made it (typed Any: Factor's module imports this one).
    M : sparse matrix
        The matrix analysed.
    kind : {"spd", "symmetric"}
        As in ``meicp.factorize.factorize``.
    prediction : Prediction, optional
        What the analysis predicts (None when the back-end cannot predict).
    state : object, optional
        The back-end's own analysis state (its handle, its ordering), for :meth:`factor`.
    """

    def __init__(self, cls: Any, M: Any, kind: str,
                 prediction: Prediction | None = None, state: Any = None) -> None:
        self.cls, self.M, self.kind, self.prediction, self.state = cls, M, kind, prediction, state

    def factor(self) -> Any:
        """The numerical factorisation, from this analysis.

        Returns
        -------
        meicp.factorize.Factor
            The factor, its ``prediction`` set from this analysis (typed Any: Factor's module
            imports this one).
        """
        factor = self.cls._from_analysis(self)
        factor.prediction = self.prediction
        return factor
