"""The NLP's derivatives assembled from one interval's (ocp.derivatives) equal CasADi's own
automatic derivatives of the same NLP, for every layout the transcription builds."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ebike_ocp.model import rider_model
from ebike_ocp.ocp.derivatives import _gather, contiguous_columns
from ebike_ocp.ocp.transcription import build_transcription
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import load_rider


def _params(rider: str) -> Params:
    if rider.startswith("eu-pedelec"):  # the motor's temperature as a state (issue 23, item 4)
        p = with_ebike(load_rider("trained-amateur").apply(Params()), "eu-pedelec")
        if rider.endswith("steps"):  # ... and the step limit (item 5): a window's lead entry
            p = p.replace(limits={"rider_step_max_w": 50.0, "climb_min_power_w": 50.0})
        return p
    return load_rider(rider).apply(Params()) if rider != "paper" else Params()


def _reference(tr, name: str) -> ca.Function:
    """CasADi's own derivative function of the transcription's NLP."""
    x, par = tr.nlp["x"], tr.nlp["p"]
    f, g = tr.nlp["f"], tr.nlp["g"]
    if name == "grad_f":
        return ca.Function("ref", [x, par], [f, ca.gradient(f, x)])
    if name == "jac_g":
        return ca.Function("ref", [x, par], [g, ca.jacobian(g, x)])
    lam_f, lam_g = ca.MX.sym("lf"), ca.MX.sym("lg", g.numel())
    hess = ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0]
    return ca.Function("ref", [x, par, lam_f, lam_g], [ca.triu(hess)])


@pytest.mark.parametrize(("rider", "scheme", "rider_parameters"), [
    ("paper", "radau", False),
    ("trained-amateur", "radau", False),
    ("trained-amateur", "legendre", True),
    ("eu-pedelec", "radau", False),
    ("eu-pedelec", "legendre", True),
    ("eu-pedelec-steps", "radau", True),
    ("eu-pedelec-steps", "legendre", False),
])
def test_windowed_derivatives_equal_casadis(rider: str, scheme: str,
                                            rider_parameters: bool) -> None:
    p = _params(rider)
    n = 4
    tr = build_transcription(p, n, 100.0, scheme=scheme, rider_parameters=rider_parameters)
    rng = np.random.default_rng(1)
    w = 0.2 + rng.random(tr.n_variables)  # scaled: order one, speeds of 2-12 m/s
    grades = rng.normal(0.0, 0.05, (n, tr.scheme.degree))
    winds = rng.normal(0.0, 2.0, (n, tr.scheme.degree))
    par = tr.parameter_vector(grades, winds, h_m=np.array([50.0, 100.0, 150.0, 80.0]),
                              elapsed_s=np.array([0.0, 10.0, 20.0, 30.0]) * 600.0)
    lam_g = rng.normal(0.0, 1.0, tr.n_g * n)
    for name, args in (("grad_f", [w, par]), ("jac_g", [w, par]),
                       ("hess_lag", [w, par, 0.7, lam_g])):
        ours = tr.derivatives[name](*args)
        ref = _reference(tr, name)(*args)
        ours, ref = (ours if isinstance(ours, tuple) else (ours,)), (
            ref if isinstance(ref, tuple) else (ref,))
        for a, b in zip(ours, ref, strict=True):
            np.testing.assert_allclose(np.asarray(ca.densify(a)), np.asarray(ca.densify(b)),
                                       rtol=1e-9, atol=1e-9, err_msg=name)
    # both rider models are covered: the paper's and the critical-power one (its lifted kink),
    # and both state layouts (with the motor's temperature: 4 states), and the windows that
    # start with the interval before's rider power (a step limit: no state of its own)
    assert rider_model(p).name == ("force-fatigue" if rider == "paper" else "critical-power")
    assert tr.n_states == (4 if rider.startswith("eu-pedelec") else 3)


def test_gather_sums_the_overlaps() -> None:
    """Three 2x2 dense blocks placed one step apart on the diagonal: the shared corners are
    the sums of two blocks' entries, the others one block's."""
    local = ca.Sparsity.dense(2, 2)
    blocks = contiguous_columns(3, 2, 1)
    sp, gathers = _gather(local, blocks, blocks, (4, 4))
    values = np.arange(1.0, 13.0)  # block k's column-major entries at 4k .. 4k + 3
    nz = np.append(values, 0.0)
    total = sum(nz[idx] for idx in gathers)
    dense = np.zeros((4, 4))
    rows, cols = sp.get_triplet()
    dense[rows, cols] = total
    expected = np.zeros((4, 4))
    for k in range(3):
        expected[k : k + 2, k : k + 2] += values[4 * k : 4 * k + 4].reshape(2, 2, order="F")
    np.testing.assert_allclose(dense, expected)


def test_gather_drops_parameters_and_mirrors_into_the_upper_triangle() -> None:
    """A map's -1 drops the entry; an upper-triangle entry the maps put below the diagonal
    lands mirrored above it; one that maps onto the diagonal is refused."""
    local = ca.Sparsity.upper(2)  # (0,0), (0,1), (1,1)
    cols = np.array([[-1, 0], [2, 1]])  # window 0: its first entry a parameter; window 1 reversed
    sp, gathers = _gather(local, cols, cols, (3, 3), upper=True)
    values = np.arange(1.0, 7.0)  # window k's entries at 3k .. 3k + 2
    total = sum(np.append(values, 0.0)[idx] for idx in gathers)
    dense = np.zeros((3, 3))
    rows, cc = sp.get_triplet()
    dense[rows, cc] = total
    expected = np.zeros((3, 3))
    expected[0, 0] = 3.0  # window 0: only (1,1) -> (0,0) survives
    expected[2, 2] = 4.0  # window 1: (0,0) -> (2,2)
    expected[1, 2] = 5.0  # (0,1) -> (2,1), mirrored to (1,2)
    expected[1, 1] = 6.0  # (1,1) -> (1,1)
    np.testing.assert_allclose(dense, expected)
    with pytest.raises(ValueError, match="diagonal"):
        _gather(local, np.array([[1, 1]]), np.array([[1, 1]]), (3, 3), upper=True)
