"""The simulator's scalar fast paths of the critical-power rider give what its numpy paths give
(the one model, two evaluations), and the CP(t) memo reuses a value only for its own rider and
time."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ebike_ocp.model import critical_power as cpm
from ebike_ocp.model import rider_model
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider

CP = load_rider("trained-amateur").apply(Params())


def test_cp_at_time_reuses_a_value_only_for_the_same_rider_and_time() -> None:
    r = CP.rider
    weaker = dataclasses.replace(r, cp_w=r.cp_w - 40.0)  # equal fields but one: another rider
    for t in (0.0, 3600.0, 14400.5):
        fresh = float(cpm.cp_at_time_w(np.array([t]), r)[0])  # the array path: no memo
        assert cpm.cp_at_time_w(t, r) == fresh and cpm.cp_at_time_w(t, r) == fresh
        assert cpm.cp_at_time_w(t, weaker) == pytest.approx(fresh - 40.0)
        assert cpm.cp_at_time_w(t + 1.0, r) < fresh or t == 0.0  # not the value at t
    # a memo, not a store: it forgets once it holds a few values
    for k in range(3 * cpm._CP_KEPT):
        cpm.cp_at_time_w(100.0, dataclasses.replace(r, cp_w=200.0 + k))
    assert len(cpm._CP_LAST) <= cpm._CP_KEPT


def test_sof_at_limit_on_floats_is_the_numpy_path() -> None:
    m = rider_model(CP)
    omega = CP.drivetrain.preferred_cadence_radps
    cp_t = float(cpm.cp_at_time_w(7200.0, CP.rider))
    for p_w in (cp_t - 10.0, cp_t + 1.0, 500.0, 1100.0, 2000.0):
        scalar = m.sof_at_limit(p_w, omega, 7200.0)
        array = m.sof_at_limit(np.array([p_w]), omega, np.array([7200.0]))[0]
        assert (math.isnan(scalar) and math.isnan(array)) or scalar == array
    assert math.isnan(m.sof_at_limit(cp_t - 10.0, omega, 7200.0))  # recovering: says nothing
    # a bank of riders (an estimator's: array-valued fields) on a float power: the numpy path
    bank = m.scaled(np.array([[0.9, 1.0, 1.1]] * len(m.identified_fields)))
    assert bank.sof_at_limit(500.0, omega).shape == (3,)


def test_the_sof_rate_on_floats_is_the_numpy_path() -> None:
    for p_w, sof in ((150.0, 0.3), (260.0, 0.0), (700.0, 0.8)):
        scalar = cpm.dsof_dt_per_s(sof, p_w, 5000.0, CP.rider)
        array = cpm.dsof_dt_per_s(np.array([sof]), np.array([p_w]), 5000.0, CP.rider)[0]
        assert type(scalar) is float and scalar == array


def test_the_derate_factor_on_floats_is_the_numpy_path() -> None:
    from ebike_ocp.model.motor_thermal import derate_factor, thermal_of

    th = thermal_of(Params().motor)
    temps = [th.ambient_c, th.derate_start_c, 0.5 * (th.derate_start_c + th.cutoff_c),
             th.cutoff_c, th.cutoff_c + 30.0]
    array = derate_factor(np.array(temps), th)
    for temp, want in zip(temps, array, strict=True):
        assert derate_factor(temp, th) == want and type(derate_factor(temp, th)) is float
    assert list(array) == [1.0, 1.0, 0.5, 0.0, 0.0]
    assert math.isnan(derate_factor(math.nan, th))


def test_force_limit_inverse_holds_late_in_a_long_ride() -> None:
    """F_max at (SOF, t) inverted at the same t gives SOF back: the MPC's estimator reads a
    clipped rider's state late in a ride (CP declined), not as a fresh rider's."""
    p = load_rider("trained-amateur").apply(Params())
    m = rider_model(p)
    omega, t_late = 9.0, 6 * 3600.0
    for sof in (0.2, 0.5, 0.8):
        f = float(m.max_pedal_force_n(sof, omega, t_late))
        assert float(m.sof_at_force_limit(f, omega, t_late)) == pytest.approx(sof, abs=1e-9)
        # read as a fresh rider's the same force says the rider is more tired than he is
        assert float(m.sof_at_force_limit(f, omega)) > sof + 0.01
