"""Deterministic MDPs stored as a successor table, never as a dense S×S×A tensor.

The feature-space MDP of the paper moves from a cell to any neighbouring cell (3**k actions,
"stay" included), clipped at the grid boundary, and ends when it enters a terminal (goal) cell.
:class:`DeterministicMDP` holds ``nxt[s, a]`` (S, A) and, derived from it once, the sparse
successor-count matrix ``M[s, s'] = #{a : nxt[s, a] = s'}`` that the soft Bellman backups use.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from irl.errors import DemonstrationError, InvalidParameterError
from irl.model.grid import FeatureGrid, StateActionSequence, neighbour_offsets

__all__ = ["DeterministicMDP", "grid_mdp", "goal_row_terminals"]


@dataclasses.dataclass(frozen=True, eq=False)
class DeterministicMDP:
    """A finite deterministic MDP with terminal states.

    Attributes:
        nxt: (S, A) int successor table: taking action a in state s leads to ``nxt[s, a]``.
        terminal: (S,) bool; an episode ends when it enters a terminal state.
        grid: The feature grid the states index, if the MDP was built from one.
    """

    nxt: np.ndarray
    terminal: np.ndarray
    grid: FeatureGrid | None = None

    def __post_init__(self) -> None:
        nxt = np.ascontiguousarray(self.nxt, dtype=np.int64)
        if nxt.ndim != 2 or nxt.shape[0] < 1 or nxt.shape[1] < 1:
            raise InvalidParameterError(f"nxt must be a non-empty (S, A) array, got {nxt.shape}")
        S = nxt.shape[0]
        if nxt.min() < 0 or nxt.max() >= S:
            raise InvalidParameterError(f"nxt entries must be state indices in 0..{S - 1}")
        terminal = np.asarray(self.terminal, dtype=bool)
        if terminal.shape != (S,):
            raise InvalidParameterError(f"terminal must have shape ({S},), got {terminal.shape}")
        if self.grid is not None and self.grid.n_states != S:
            raise InvalidParameterError(
                f"grid has {self.grid.n_states} cells but nxt has {S} states"
            )
        object.__setattr__(self, "nxt", nxt)
        object.__setattr__(self, "terminal", terminal)

    @property
    def n_states(self) -> int:
        """Number of states S."""
        return int(self.nxt.shape[0])

    @property
    def n_actions(self) -> int:
        """Number of actions A."""
        return int(self.nxt.shape[1])

    @functools.cached_property
    def successor_matrix(self) -> sp.csr_matrix:
        """(S, S) sparse counts ``M[s, s'] = #{a : nxt[s, a] = s'}`` (at most A per row)."""
        S, A = self.nxt.shape
        rows = np.repeat(np.arange(S), A)
        m = sp.csr_matrix((np.ones(S * A), (rows, self.nxt.ravel())), shape=(S, S))
        m.sum_duplicates()
        return m

    @functools.cached_property
    def predecessor_matrix(self) -> sp.csr_matrix:
        """(S, S) sparse ``M.T`` in CSR form, for the forward (visitation) pass."""
        return self.successor_matrix.T.tocsr()

    def with_terminal(self, terminal: npt.ArrayLike) -> DeterministicMDP:
        """The same transitions with another terminal set (the sparse matrices are shared)."""
        new = DeterministicMDP(self.nxt, np.asarray(terminal, dtype=bool), self.grid)
        for name in ("successor_matrix", "predecessor_matrix"):
            if name in self.__dict__:
                new.__dict__[name] = self.__dict__[name]
        return new

    def check_sequence(self, seq: StateActionSequence, *, index: int | None = None) -> None:
        """Raise :class:`DemonstrationError` unless every step of ``seq`` is a legal action."""
        label = "demonstration" if index is None else f"demonstration {index}"
        s = np.asarray(seq.states)
        a = np.asarray(seq.actions)
        if s.min() < 0 or s.max() >= self.n_states:
            raise DemonstrationError(f"{label} visits a state outside 0..{self.n_states - 1}")
        if len(a) and (a.min() < 0 or a.max() >= self.n_actions):
            raise DemonstrationError(f"{label} uses an action outside 0..{self.n_actions - 1}")
        bad = np.flatnonzero(self.nxt[s[:-1], a] != s[1:])
        if len(bad):
            t = int(bad[0])
            raise DemonstrationError(
                f"{label}: step {t} from state {s[t]} with action {a[t]} leads to "
                f"{self.nxt[s[t], a[t]]}, not to the recorded state {s[t + 1]}"
            )


def grid_mdp(grid: FeatureGrid, terminal: npt.ArrayLike | None = None) -> DeterministicMDP:
    """Neighbour-move MDP on a feature grid: 3**k actions, moves clipped at the boundary.

    Args:
        grid: The feature grid.
        terminal: (S,) bool terminal cells; default none (fixed-length episodes).
    """
    offsets = neighbour_offsets(grid.k)  # (A, k)
    bins = grid.unravel(np.arange(grid.n_states))  # (S, k)
    moved = np.clip(bins[:, None, :] + offsets[None, :, :], 0, np.asarray(grid.shape) - 1)
    nxt = grid.ravel(moved)  # (S, A)
    term = np.zeros(grid.n_states, bool) if terminal is None else np.asarray(terminal, bool)
    return DeterministicMDP(nxt=nxt, terminal=term, grid=grid)


def goal_row_terminals(grid: FeatureGrid, *, axis: int = 0, max_bin: int = 0) -> np.ndarray:
    """(S,) bool: cells whose bin along ``axis`` is at most ``max_bin``.

    With the paper's features, phi0 = distance to the goal, so the cells of the phi0 = 0 row are
    where a demonstration ends.
    """
    bins = grid.unravel(np.arange(grid.n_states))
    return bins[:, axis] <= max_bin
