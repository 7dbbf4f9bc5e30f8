"""The NLP's Jacobian and Lagrangian Hessian, assembled from one interval's, derived in SX.

The collocation NLP is a sum over intervals: interval i's constraints and its share of the
objective depend only on its *window* of the decision vector, its start state and its block
(``Transcription``'s layout puts them side by side: ``w[n_w i : n_w i + N_STATES + n_w]``,
and with a limit on the rider's power steps the interval before's rider power ahead of it),
and the rest of the objective is linear (the final SOC's price). So the constraint Jacobian
is the windows' Jacobians side by side, and the Hessian of the Lagrangian the sum of the
windows' Hessians, overlapping only in the shared states.

CasADi's automatic derivatives through the mapped MX interval (its default for this NLP) cost
about 36 ms per IPOPT iteration on the century's 1,214 intervals (half of a solve); the whole
NLP expanded to SX evaluates 10 times faster but takes 3 s of build per 1,000 intervals and
is paid again at every mesh. Here one window's Jacobian and Hessian are derived in SX once,
in milliseconds, mapped over the intervals, and their nonzeros gathered into the NLP's
sparsity: SX evaluation at the cost of an MX build (docs/performance.md). IPOPT takes them
as ``nlpsol``'s ``jac_g`` and ``hess_lag`` options.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np


def _split(window: ca.Function) -> tuple[list[ca.SX], ca.SX, ca.SX]:
    """``window``'s inputs as SX symbols and its two outputs (g, f) on them."""
    ins = [ca.SX.sym(window.name_in(k), window.sparsity_in(k)) for k in range(window.n_in())]
    g, f = window(*ins)
    return ins, g, f


def window_derivatives(window: ca.Function) -> dict[str, ca.Function]:
    """One window's functions, in SX, each computing only what it needs.

    ``window(z, par, rider, secondary) -> (g, f)``: the interval's constraints and its share
    of the objective. Returns ``g`` and ``f`` alone, ``grad(...) -> (f, df/dz)``,
    ``jac(...) -> (g, dg/dz)`` and ``hess(..., lam_f, lam_g) -> triu(d2(lam_f f + lam_g' g)/dz2)``.
    """
    ins, g, f = _split(window)
    z = ins[0]
    lam_f = ca.SX.sym("lam_f")
    lam_g = ca.SX.sym("lam_g", g.numel())
    lagrangian = lam_f * f + ca.dot(lam_g, g)
    return {
        "g": ca.Function("window_g", ins, [g]),
        "f": ca.Function("window_f", ins, [f]),
        "grad": ca.Function("window_grad", ins, [f, ca.gradient(f, z)]),
        "jac": ca.Function("window_jac", ins, [g, ca.jacobian(g, z)]),
        "hess": ca.Function("window_hess", [*ins, lam_f, lam_g],
                            [ca.triu(ca.hessian(lagrangian, z)[0])]),
    }


def _gather(local: ca.Sparsity, row_map: np.ndarray, col_map: np.ndarray,
            shape: tuple[int, int], upper: bool = False
            ) -> tuple[ca.Sparsity, list[np.ndarray]]:
    """The sparsity of copies of ``local``, copy i's local row r and column c placed at
    (``row_map[i, r]``, ``col_map[i, c]``), and for each of its nonzeros the indices of the
    copies' nonzeros that add up to it (lists of equal length, padded with the index one past
    the last: a zero appended there). A map's -1 drops the entry (a window's input that is a
    parameter, not a variable). ``upper``: ``local`` is the upper triangle of a symmetric
    matrix, and so is the result (an entry the maps put below the diagonal is mirrored)."""
    r_loc = np.array(local.get_triplet()[0], dtype=np.int64)
    c_loc = np.array(local.get_triplet()[1], dtype=np.int64)
    n = row_map.shape[0]
    rows = np.asarray(row_map)[:, r_loc].ravel()
    cols = np.asarray(col_map)[:, c_loc].ravel()
    if upper:
        if np.any((rows == cols) & np.tile(r_loc != c_loc, n) & (rows >= 0)):
            raise ValueError("an off-diagonal entry maps onto the diagonal")
        rows, cols = np.minimum(rows, cols), np.maximum(rows, cols)
    position = np.flatnonzero((rows >= 0) & (cols >= 0))  # in the copies' nonzeros
    keys = cols[position] * shape[0] + rows[position]  # column-major: the order of nonzeros
    unique, inverse = np.unique(keys, return_inverse=True)
    order = position[np.argsort(inverse, kind="stable")]
    counts = np.bincount(inverse, minlength=unique.size)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pad = rows.size  # the appended zero
    gathers = []
    for k in range(int(counts.max())):
        has = counts > k
        idx = np.full(unique.size, pad)
        idx[has] = order[starts[has] + k]
        gathers.append(idx)
    # compressed column storage straight from the sorted keys (Sparsity.triplet on Python
    # lists takes over a second on the century)
    cols_u, rows_u = np.divmod(unique, shape[0])
    colind = np.concatenate([[0], np.cumsum(np.bincount(cols_u, minlength=shape[1]))])
    sp = ca.Sparsity(shape[0], shape[1], colind.astype(int).tolist(),
                     rows_u.astype(int).tolist())
    return sp, gathers


def contiguous_columns(n: int, n_z: int, step: int) -> np.ndarray:
    """The column map of ``n`` windows of ``n_z`` entries, window i at ``w[step i :]``."""
    return step * np.arange(n)[:, None] + np.arange(n_z)[None, :]


def _scatter(values: ca.MX, sp: ca.Sparsity, gathers: list[np.ndarray]) -> ca.MX:
    """The matrix of sparsity ``sp`` whose nonzeros are the sums :func:`_gather` names of
    ``values``' nonzeros (the mapped windows' outputs, block after block)."""
    nz = ca.vertcat(values.nz[:], ca.MX(1, 1))
    total = nz[gathers[0].tolist()]
    for idx in gathers[1:]:
        total = total + nz[idx.tolist()]
    return ca.MX(sp, total)


def windowed_nlp(window: ca.Function, *, w: ca.MX, par: ca.MX, windows: list[ca.MX],
                 f_linear: ca.MX, columns: np.ndarray,
                 derivatives: dict[str, ca.Function] | None = None,
                 ) -> tuple[dict[str, ca.MX], dict[str, Any]]:
    """The NLP ``{x: w, p: par, f, g}`` and ``nlpsol``'s ``grad_f``, ``jac_g`` and
    ``hess_lag`` options for it: constraints ``vec(G)`` and objective ``sum(F) + f_linear``
    with ``G, F = window.map(N)(*windows)`` (N columns). ``windows``: the mapped inputs (the
    windows' decision variables first), MX expressions of ``w`` and ``par``; ``columns`` (N x
    the window's length): the entry of ``w`` each of window i's variables is, -1 where it is
    a parameter (:func:`contiguous_columns` for windows side by side); ``f_linear``: the rest
    of the objective, linear in ``w`` (its Hessian is not added); ``derivatives``: the
    window's :func:`window_derivatives`, if made already."""
    n = int(windows[0].size2())
    n_x = int(w.numel())
    fun = derivatives if derivatives is not None else window_derivatives(window)
    n_g = int(fun["g"].numel_out(0))
    G = fun["g"].map(n, "serial")(*windows)
    f = ca.sum2(fun["f"].map(n, "serial")(*windows)) + f_linear
    nlp = {"x": w, "p": par, "f": f, "g": ca.vec(G)}

    f_all, df_all = fun["grad"].map(n, "serial")(*windows)
    one = np.zeros((n, 1), dtype=np.int64)
    df_sp, df_gather = _gather(fun["grad"].sparsity_out(1), columns, one, (n_x, 1))
    gradient = _scatter(df_all, df_sp, df_gather) + ca.gradient(f_linear, w)
    grad_f = ca.Function("nlp_grad_f", [w, par], [ca.sum2(f_all) + f_linear, gradient],
                         ["x", "p"], ["f", "grad_f_x"])
    g_all, j_all = fun["jac"].map(n, "serial")(*windows)
    j_sp, j_gather = _gather(fun["jac"].sparsity_out(1), contiguous_columns(n, n_g, n_g),
                             columns, (n_g * n, n_x))
    jac_g = ca.Function("nlp_jac_g", [w, par], [ca.vec(g_all), _scatter(j_all, j_sp, j_gather)],
                        ["x", "p"], ["g", "jac_g_x"])
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", n_g * n)
    h_all = fun["hess"].map(n, "serial")(*windows, ca.repmat(lam_f, 1, n),
                                          ca.reshape(lam_g, n_g, n))
    h_sp, h_gather = _gather(fun["hess"].sparsity_out(0), columns, columns, (n_x, n_x),
                             upper=True)
    hess_lag = ca.Function("nlp_hess_l", [w, par, lam_f, lam_g],
                           [_scatter(h_all, h_sp, h_gather)],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return nlp, {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess_lag}
