"""Quadrature grids for the Fourier integrals.

The spectra integrated here oscillate with a period 2 pi / L set by the source's extent L
along each axis and decay as exp(-2 s h) with the distance h between the source and the
plate. Gauss-Legendre panels one period wide capture the oscillation; the cutoff
s_max = cutoff / h the decay.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

import numpy as np
from annotated_types import Ge, Gt

from pmeds_ros.physics.arrays import FloatArray


@dataclass(frozen=True)
class SpectralGrid:
    """Resolution of the Fourier integrals. `refined(2)` doubles every density."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    nodes_per_panel: Annotated[int, Ge(2)] = 10  # Gauss-Legendre nodes per panel
    panels_per_period: Annotated[float, Gt(0)] = 1.0  # panels per oscillation period 2 pi / L
    cutoff: Annotated[float, Gt(0)] = 10.0  # s_max * h, dimensionless; the tail is below exp(-2 cutoff)

    def refined(self, factor: float) -> SpectralGrid:
        return SpectralGrid(
            nodes_per_panel=self.nodes_per_panel,
            panels_per_period=self.panels_per_period * factor,
            cutoff=self.cutoff * (1.0 + 0.5 * (factor - 1.0)),
        )


def half_line_nodes(k_max: float, extent: float, grid: SpectralGrid) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes and weights on (0, k_max) for a source of `extent` m.

    Returns (k, w), 1-D arrays in rad/m; sum(w * f(k)) approximates the integral of f."""
    period = 2.0 * np.pi / extent
    width = period / grid.panels_per_period
    n_panels = max(1, int(np.ceil(k_max / width)))
    edges = np.linspace(0.0, n_panels * width, n_panels + 1)
    x, wx = np.polynomial.legendre.leggauss(grid.nodes_per_panel)
    half = 0.5 * (edges[1:] - edges[:-1])
    mid = 0.5 * (edges[1:] + edges[:-1])
    k = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    w = (half[:, None] * wx[None, :]).ravel()
    return k, w


def full_line_nodes(k_max: float, extent: float, grid: SpectralGrid) -> tuple[FloatArray, FloatArray]:
    """Nodes and weights on (-k_max, k_max), symmetric about 0 (see `half_line_nodes`)."""
    k, w = half_line_nodes(k_max, extent, grid)
    return np.concatenate([-k[::-1], k]), np.concatenate([w[::-1], w])


def sinc(x: FloatArray) -> FloatArray:
    """sin(x) / x with sinc(0) = 1 (numpy's sinc is normalised by pi)."""
    result: FloatArray = np.sinc(x / np.pi)
    return result
