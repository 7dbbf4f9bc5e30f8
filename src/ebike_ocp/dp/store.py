"""The value function of a DP solve, whole or at checkpoints.

On a century at the paper's grid the value function of every node is 3,036 x 31 x 25 x 85
float32, 800 MB, and the forward pass reads one node at a time, in order. A
:class:`ValueStore` keeps the backward pass's value at every ``every``-th node (and the
finish) and, when a node between two checkpoints is asked for, recomputes that block from the
checkpoint at its end (the same stages, the same kernel: bit for bit the values of a whole
backward pass) and keeps the block until another is asked for. The forward pass thus costs
one more backward pass and holds about 2 sqrt(N) nodes instead of N. A solve keeps every node
(``every`` 1, nothing recomputed) when the whole fits ``DPSettings.keep_value_mb`` (by default
a quarter of the memory available, :func:`ebike_ocp.dp.grid.keep_value_limit_mb`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ebike_ocp.dp.backward_pass import KernelSettings, StageSolver

Progress = Callable[[str, int, int], None]


def checkpoint_spacing(n_segments: int) -> int:
    """Nodes between checkpoints: about sqrt(N), the spacing that holds the fewest nodes."""
    return max(1, math.ceil(math.sqrt(n_segments)))


class ValueStore:
    """Node values of a backward pass, (N + 1) x grid shape, read as ``store[node]``.

    ``every``: the checkpoint spacing (1 keeps every node: nothing is recomputed).
    ``recomputed_stages`` counts the stages run again for blocks."""

    def __init__(self, solver: StageSolver, every: int) -> None:
        self.solver = solver
        self.n = solver.n
        self.every = max(1, int(every))
        self.node_shape = solver.grid.shape
        self.checkpoints: dict[int, np.ndarray] = {}
        self._block: tuple[int, np.ndarray] | None = None  # (first node, values)
        self.recomputed_stages = 0

    # the array protocol of what DPTable reads --------------------------------------------
    @property
    def shape(self) -> tuple[int, ...]:
        return (self.n + 1, *self.node_shape)

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(np.float32)

    @property
    def ndim(self) -> int:
        return len(self.shape)

    def __len__(self) -> int:
        return self.n + 1

    @property
    def nbytes(self) -> int:
        """What the store holds now: its checkpoints and its current block, bytes."""
        held = sum(c.nbytes for c in self.checkpoints.values())
        return held + (0 if self._block is None else self._block[1].nbytes)

    @property
    def whole_nbytes(self) -> int:
        """What the value function of every node would take, bytes."""
        return int(np.prod(self.shape)) * 4

    def _is_checkpoint(self, node: int) -> bool:
        return node % self.every == 0 or node == self.n

    # ------------------------------------------------------------------------------------
    def run(self, progress: Progress) -> ValueStore:
        """The backward pass from the finish, keeping the checkpoints."""
        n, solver = self.n, self.solver
        every_report = max(1, n // 200)
        nxt = solver.terminal()
        self.checkpoints[n] = nxt.copy()
        cur = np.empty_like(nxt)
        whole = self.every == 1  # every node kept: each one its own array, no copy
        with KernelSettings():
            for i, inputs in solver.stages(range(n - 1, -1, -1)):
                solver.step(i, nxt, cur, inputs)
                if whole:
                    self.checkpoints[i] = cur
                    nxt, cur = cur, np.empty_like(cur)
                    continue
                if self._is_checkpoint(i):
                    self.checkpoints[i] = cur.copy()
                nxt, cur = cur, nxt
                if i % every_report == 0:
                    progress("backward", n - i, n)
        progress("backward", n, n)
        return self

    def __getitem__(self, node: Any) -> np.ndarray:
        node = int(node)
        if node < 0:
            node += self.n + 1
        if not 0 <= node <= self.n:
            raise IndexError(f"node {node} outside 0..{self.n}")
        if node in self.checkpoints:
            return self.checkpoints[node]
        first = (node // self.every) * self.every
        if self._block is None or self._block[0] != first:
            self._block = None  # free the previous block before the next one is built
            self._block = (first, self._recompute(first))
        return self._block[1][node - first]

    def _recompute(self, first: int) -> np.ndarray:
        """Nodes first .. last of a block (last the next checkpoint), from the checkpoint."""
        last = min(first + self.every, self.n)
        block = np.empty((last - first + 1, *self.node_shape), dtype=np.float32)
        block[-1] = self.checkpoints[last]
        with KernelSettings():
            for i, inputs in self.solver.stages(range(last - 1, first, -1)):
                self.solver.step(i, block[i - first + 1], block[i - first], inputs)
                self.recomputed_stages += 1
        block[0] = self.checkpoints[first]
        return block

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        """Every node (a saved table): the blocks recomputed one after the other."""
        out = np.empty(self.shape, dtype=np.float32)
        for node in range(self.n + 1):
            out[node] = self[node]
        return out if dtype is None else out.astype(dtype, copy=False)
