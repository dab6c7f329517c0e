"""What the rod object of every rod model shares: its model by name, its sizes and lumped masses,
and its pieces after fracture (each link a material element or a crack's gap, link_on)."""

from __future__ import annotations

import copy
from typing import ClassVar

import numpy as np

from .base import RodModel, rod_model


class RodTopology:
    """The shared part of a rod model's rod object (a dataclass with its state's fields: positions
    (M, 3), link_on (M-1,), rest_lengths (M-1,), material, ...; rod_model_name names its model)."""

    #: the rod model whose state this is (rods.rod_model)
    rod_model_name: ClassVar[str] = ""

    @property
    def model(self) -> "RodModel":
        """The rod model whose state this is (its kernels, time step, split)."""
        return rod_model(self.rod_model_name)

    def copy(self):
        """A copy with its own arrays (the immutable Material shared)."""
        twin = copy.copy(self)
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):
                setattr(twin, name, value.copy())
        return twin

    @property
    def n_vertices(self) -> int:
        """M."""
        return self.positions.shape[0]

    @property
    def n_links(self) -> int:
        """M - 1 (edges and gaps)."""
        return self.link_on.shape[0]

    @property
    def n_elements(self) -> int:
        """Number of material links (edges, elements)."""
        return int(np.count_nonzero(self.link_on))

    @property
    def vertex_mass(self) -> np.ndarray:
        """Lumped mass of each vertex, rho A times half its adjacent rest lengths (M,) [kg]."""
        half = np.where(self.link_on, 0.5 * self.rest_lengths, 0.0) * self.material.mass_per_length
        mass = np.zeros(self.n_vertices)
        mass[:-1] += half
        mass[1:] += half
        return mass

    @property
    def arc_length(self) -> np.ndarray:
        """Material (rest) arc-length coordinate of each vertex (M,) [m]; both sides of a crack share it."""
        return np.concatenate(([0.0], np.cumsum(np.where(self.link_on, self.rest_lengths, 0.0))))

    def pieces(self) -> list[tuple[int, int]]:
        """(first vertex, last vertex) of every connected piece, in order along the rod."""
        out, start = [], 0
        for j in range(self.n_links):
            if not self.link_on[j]:
                out.append((start, j))
                start = j + 1
        out.append((start, self.n_vertices - 1))
        return out

    def piece_of_vertex(self) -> np.ndarray:
        """Index of the piece each vertex belongs to (M,)."""
        return np.concatenate(([0], np.cumsum(~self.link_on)))

    def piece_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Arc length of the first and last vertex of each vertex's piece (M,), (M,) [m]."""
        s = self.arc_length
        ends = np.array(self.pieces())
        piece = self.piece_of_vertex()
        return s[ends[piece, 0]], s[ends[piece, 1]]

    def piece_lengths(self) -> np.ndarray:
        """Rest length of every piece (P,) [m]."""
        s = self.arc_length
        return np.array([s[b] - s[a] for a, b in self.pieces()])

