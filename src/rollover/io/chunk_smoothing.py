"""A log chunk's channels smoothed for the plausibility relations (:mod:`rollover.io.plausibility`).

A moving average over a few samples (0.1 s), the previous chunk's tail prepended so that the
rows at a chunk's edge get their neighbours; the rows away from both edges of the smoothing;
the missing samples within the window of any channel; the time derivative.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    n = min(n, x.size)  # np.convolve's "same" is as long as the longer input
    if n <= 1:
        return x
    kernel = np.ones(n) / n
    return np.convolve(x, kernel, mode="same")


class SmoothedChunk:
    """A chunk (after the previous chunk's tail) whose channels are read smoothed.

    Parameters
    ----------
    data : pandas.DataFrame
        The rows: the previous chunk's tail and this chunk.
    t : numpy.ndarray
        Their times [s].
    n : int
        Samples the moving average takes.
    inner : slice
        The rows judged here: away from both edges of the smoothing.
    """

    def __init__(self, data: pd.DataFrame, t: np.ndarray, n: int, inner: slice):
        self.data, self.t, self.n, self.inner = data, t, n, inner

    def col(self, name: str) -> np.ndarray:
        """A channel smoothed (a missing sample as 0).

        Parameters
        ----------
        name : str
            The column.

        Returns
        -------
        numpy.ndarray
        """
        return _smooth(np.nan_to_num(self.data[name].to_numpy(dtype=float)), self.n)

    def valid(self, *names: str) -> np.ndarray:
        """Whether no sample is missing within the smoothing window of any of the channels.

        Parameters
        ----------
        *names : str
            The columns.

        Returns
        -------
        numpy.ndarray
            Boolean per row.
        """
        missing = np.zeros(len(self.t))
        for name in names:
            missing += _smooth(np.isnan(self.data[name].to_numpy(dtype=float)).astype(float), self.n)
        return missing < 1e-9

    def deriv(self, x: np.ndarray) -> np.ndarray:
        """The time derivative of a row-aligned series.

        Parameters
        ----------
        x : numpy.ndarray
            Per row.

        Returns
        -------
        numpy.ndarray
        """
        return np.gradient(x, self.t)
