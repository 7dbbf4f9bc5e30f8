"""The refined mesh solved in windows around the cut intervals (ocp.windows): which windows,
their meshes, the stitched plan against the refined mesh solved whole, and the fallback."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebike_ocp.mesh import collocation_scheme, mesh_on_nodes
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.ocp import windows as win_mod
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route


@given(st.lists(st.booleans(), min_size=1, max_size=80), st.integers(0, 6))
@settings(max_examples=200, deadline=None)
def test_windows_cover_every_cut_interval_and_no_more_than_the_margin(cut: list[bool],
                                                                      margin: int) -> None:
    cut_a = np.array(cut)
    runs = win_mod.window_runs(cut_a, margin)
    inside = np.zeros(cut_a.size, dtype=bool)
    for a, b in runs:
        assert 0 <= a < b <= cut_a.size
        inside[a:b] = True
    assert np.all(inside[cut_a])  # every cut interval is in a window
    # sorted, disjoint and not touching (touching windows are one)
    assert all(runs[k][1] < runs[k + 1][0] for k in range(len(runs) - 1))
    cuts = np.flatnonzero(cut_a)
    for i in np.flatnonzero(inside):  # each interval of a window is near a cut one
        assert np.min(np.abs(cuts - i)) <= margin
    assert len(runs) == 0 or cut_a.any()


def test_a_window_mesh_is_the_refined_mesh_s_own_intervals(climb_route: Route) -> None:
    p = Params()
    scheme = collocation_scheme(3, "radau")
    fine = mesh_on_nodes(climb_route, np.linspace(0.0, 5000.0, 81), p, scheme)
    coarse = mesh_on_nodes(climb_route, fine.nodes_m[::4], p, scheme)
    cut = np.zeros(coarse.n_intervals, dtype=bool)
    cut[[3, 12]] = True
    wins = win_mod.windows_on(coarse, cut, fine, margin=1)
    assert [(w.first, w.end) for w in wins] == [(8, 20), (44, 56)]
    for w in wins:
        assert w.mesh.nodes_m[0] == fine.nodes_m[w.first]
        assert w.mesh.nodes_m[-1] == fine.nodes_m[w.end]
        for mine, whole in zip(w.mesh.point_inputs(3), fine.point_inputs(3), strict=True):
            np.testing.assert_array_equal(mine, whole[w.first:w.end])


@pytest.fixture(scope="module")
def windowed_and_whole(climb_route: Route) -> tuple[Any, Any]:
    """The climb's default plan (the trained amateur: a long-ride decline, so the windows
    share the fixed point's reference times), refined in windows and refined whole."""
    p = load_rider("trained-amateur").apply(Params())
    windowed = solve_route(climb_route, p, OcpSettings())
    whole = solve_route(climb_route, p, OcpSettings(refine_in_windows=False))
    return windowed, whole


def test_the_windows_plan_is_the_whole_refinement_s_to_a_few_hundredths(
        windowed_and_whole) -> None:
    windowed, whole = windowed_and_whole
    s = windowed.plan.summary
    rounds = s["mesh_refinement"]
    win = [r for r in rounds if "windows" in r]
    assert win and win[0]["warm_start"] == "windows (ends held)"
    record = win[0]["windows"]
    assert record["count"] >= 1 and 0 < record["intervals"] < record["of_intervals"]
    assert all(st_ in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
               for st_ in record["statuses"])
    # a window cannot move charge or fatigue to the rest of the ride: a little slower than
    # the refined mesh solved whole, never by more than 0.05 % on the climb
    t_w, t_whole = windowed.plan.travel_time_s, whole.plan.travel_time_s
    assert t_whole - 0.5 <= t_w <= t_whole * 1.0005
    assert s["constraint_violation"] < 1e-6  # stitched, still a solution of the refined NLP
    assert s["iterations_total"] == sum(r["iterations"] for r in rounds) + s.get(
        "coarse_start", {}).get("iterations", 0)
    # the long-ride decline's reference: one fixed point for the stitched plan
    assert s["elapsed_time_reference"]["converged"]
    assert s["optimality"].startswith("locally optimal")


def test_outside_its_windows_the_plan_is_the_first_mesh_s(climb_route: Route,
                                                          windowed_and_whole) -> None:
    """The first mesh's plan (its fixed point closed, as before the windows: the plan of
    ``refine_rounds=0``) row for row wherever no window lies, the windows' ends included."""
    windowed, _ = windowed_and_whole
    p = load_rider("trained-amateur").apply(Params())
    first = solve_route(climb_route, p, OcpSettings(refine_rounds=0)).plan.table
    spans = [span for r in windowed.plan.summary["mesh_refinement"] if "windows" in r
             for span in r["windows"]["spans_m"]]
    tab = windowed.plan.table
    x = tab["distance_m"].to_numpy(float)
    outside = np.ones(x.size, dtype=bool)  # the states: a window's end rows are held
    before = np.ones(x.size, dtype=bool)  # the controls: a row's belong to the interval after
    for a, b in spans:
        outside &= ~((x > a) & (x < b))
        before &= ~((x >= a) & (x < b))
    before[-1] = False  # the finish's row repeats the last interval's controls
    assert 0 < before.sum() <= outside.sum() < x.size
    theirs = first.set_index("distance_m")
    mine_rows = tab[outside].set_index("distance_m")
    saved = mine_rows["soc"].to_numpy(float) - theirs.loc[mine_rows.index, "soc"].to_numpy(float)
    # the SOC: the charge a window saves is carried on, so the rest of the ride holds the
    # first mesh's SOC plus what the windows before it saved, never less
    assert np.all(saved >= -1e-7) and np.all(np.diff(saved) >= -1e-7)
    # the SOF: a window that ends less fatigued leaves the rest of the ride less fatigued
    # (carried on through its dynamics), never more
    assert np.all(mine_rows["sof"].to_numpy(float)
                  <= theirs.loc[mine_rows.index, "sof"].to_numpy(float) + 1e-7)
    for rows, cols in ((outside, ("v_mps",)),
                       (before, ("p_rider_w", "p_em_w", "brake_n"))):
        mine = tab[rows].set_index("distance_m")
        for col in cols:
            np.testing.assert_allclose(mine[col].to_numpy(float),
                                       theirs.loc[mine.index, col].to_numpy(float),
                                       rtol=0, atol=1e-7, err_msg=col)


def test_what_solves_its_refined_meshes_whole() -> None:
    from ebike_ocp.ocp.solve import in_windows

    p = Params()
    assert in_windows(p, OcpSettings())
    assert not in_windows(p, OcpSettings.accurate())  # --accurate
    # Legendre's end states are not collocation points: not carried over exactly
    assert not in_windows(p, OcpSettings(scheme="legendre"))
    # the followable step limit: windows too, tied to the powers before and after them
    assert in_windows(p.replace(limits={"rider_step_max_w": 50.0}), OcpSettings())


@pytest.mark.slow  # two refined solves of the climb, about 6 s: the unit tests above cover
# each tie; this is the whole plan's
def test_a_followable_plan_refined_in_windows_keeps_its_steps(climb_route: Route) -> None:
    """With the step limit a window's first step starts from the power before it and its last
    interval's power is bounded by the step into the plan after it: the stitched plan has no
    jump over the limit anywhere, at the windows' edges included."""
    from ebike_ocp.metrics.followable import rider_power_steps

    p = load_rider("trained-amateur").apply(Params()).replace(
        limits={"rider_step_max_w": 50.0, "climb_min_power_w": 50.0})
    windowed = solve_route(climb_route, p, OcpSettings())
    whole = solve_route(climb_route, p, OcpSettings(refine_in_windows=False))
    rounds = windowed.plan.summary["mesh_refinement"]
    assert any(r["warm_start"] == "windows (ends held)" for r in rounds)
    for res in (windowed, whole):
        steps = rider_power_steps(res.plan.table, "nlp", {"rider_step_max_w": 50.0,
                                                          "climb_min_power_w": 50.0})
        assert steps["jumps_over_step"] == 0 and steps["zero_rows_on_climbs"] == 0
        assert res.plan.summary["constraint_violation"] < 1e-6
    assert windowed.plan.travel_time_s <= whole.plan.travel_time_s * 1.0005


def test_a_window_that_fails_falls_back_to_the_whole_refined_mesh(
        climb_route: Route, monkeypatch: pytest.MonkeyPatch, windowed_and_whole) -> None:
    real = win_mod._solve_window

    def failing(*args: Any, **kwargs: Any) -> tuple[dict[str, Any], float]:
        raw, built_s = real(*args, **kwargs)
        return {**raw, "success": False, "return_status": "Maximum_Iterations_Exceeded"}, built_s

    monkeypatch.setattr(win_mod, "_solve_window", failing)
    p = load_rider("trained-amateur").apply(Params())
    res = solve_route(climb_route, p, OcpSettings())
    rounds = res.plan.summary["mesh_refinement"]
    assert any(r["warm_start"].startswith("primal-dual (windows failed") for r in rounds)
    assert res.plan.converged
    _, whole = windowed_and_whole
    assert res.plan.travel_time_s == pytest.approx(whole.plan.travel_time_s, abs=0.05)


@pytest.mark.parametrize("rider", ["paper", "trained-amateur"])
def test_carrying_a_state_on_keeps_every_collocation_equation(climb_route: Route,
                                                              rider: str) -> None:
    """The rest of a plan ridden again from a lower SOF (carry_on): the SOF's collocation
    equations of every interval after it hold as they did (both rider models' SOF rates are
    affine in SOF, and it enters no other state's rate), the SOF lower all the way, the
    other states unchanged."""
    from ebike_ocp.ocp.solve import constraint_values

    p = Params() if rider == "paper" else load_rider(rider).apply(Params())
    res = solve_route(climb_route, p, OcpSettings(refine_rounds=0, coarse_start_every=1))
    tr, mesh, w = res.transcription, res.mesh, np.array(res.w)
    elapsed = np.cumsum(mesh.h_m / 8.0)  # any reference: the NLP's parameters, held fixed
    par = tr.parameters_on(mesh, elapsed_s=elapsed)
    before = constraint_values(tr, w, par)
    node = 40
    changed = w.copy()
    changed[tr.node_state_slice(0).start + 1] -= 0.02  # the start, so nothing before breaks
    win_mod.carry_on(tr, changed, par, 1, 0, -0.02)
    after = constraint_values(tr, changed, par)
    rows = (np.arange(tr.n_intervals)[:, None] * tr.n_g
            + tr.n_states * np.arange(tr.scheme.degree)[None, :] + 1).ravel()
    np.testing.assert_allclose(after[rows], before[rows], rtol=0, atol=1e-12)
    nodes_b = np.array([w[tr.node_state_slice(k)] for k in range(node, tr.n_intervals + 1)])
    nodes_a = np.array([changed[tr.node_state_slice(k)] for k in range(node,
                                                                        tr.n_intervals + 1)])
    assert np.all(nodes_a[:, 1] <= nodes_b[:, 1]) and np.any(nodes_a[:, 1] < nodes_b[:, 1])
    np.testing.assert_array_equal(np.delete(nodes_a, 1, axis=1), np.delete(nodes_b, 1, axis=1))


def test_a_window_steps_from_the_power_before_it_and_into_the_power_after_it(
        climb_route: Route, monkeypatch: pytest.MonkeyPatch) -> None:
    """A window solved between a plan whose power after it is 200 W above the window's own:
    its last interval's power ends within the step of it, and its first within the step of
    the power before; without those ties (_step_links cut) it does not."""
    from ebike_ocp.ocp.solve import _build, solver_options

    p = load_rider("trained-amateur").apply(Params()).replace(
        limits={"rider_step_max_w": 50.0, "climb_min_power_w": 50.0})
    settings = OcpSettings(refine_rounds=0)
    res = solve_route(climb_route, p, settings)
    tr, mesh = res.transcription, res.mesh
    # a window that ends on steady grade (a change under a point: the step is the limit)
    steady = np.flatnonzero(np.abs(np.diff(mesh.grade)) < 0.005) + 1
    end = int(steady[(steady > 60) & (steady < mesh.n_intervals - 5)][0])
    first = end - 30
    w = np.array(res.w)
    us0 = float(tr.scaling.control[0])
    nxt = tr.block_slice(end).start
    w[nxt] += 200.0 / us0  # the plan after the window now starts 200 W higher
    now = {"w": w, "lam_x": np.array(res.lam_x), "lam_g": np.array(res.lam_g)}
    win = win_mod.Window(first, end, win_mod.window_mesh(mesh, first, end))
    _, warm = solver_options(p, settings)

    def last_and_first(links: bool) -> tuple[float, float]:
        if not links:
            monkeypatch.setattr(win_mod, "_step_links", lambda *a: (None, None))
        grades = mesh.point_inputs(tr.scheme.degree)[0]
        raw, _ = win_mod._solve_window(tr, grades, win, now, None, settings,
                                       lambda n: _build(p, settings, n, warm))
        assert raw["success"]
        trw_blocks = raw["w"][tr.n_states:].reshape(end - first, tr.n_w)
        return float(trw_blocks[-1, 0]) * us0, float(trw_blocks[0, 0]) * us0

    p_next = float(w[nxt]) * us0
    p_before = float(w[tr.block_slice(first - 1).start]) * us0
    dg_first = abs(mesh.grade[first] - mesh.grade[first - 1])
    reach_first = 50.0 + p.total_mass_kg * 9.81 * 14.0 * (dg_first if dg_first >= 0.01 else 0.0)
    last, first_p = last_and_first(True)
    assert abs(last - p_next) <= 50.0 and abs(first_p - p_before) <= reach_first + 1e-6
    last_free, _ = last_and_first(False)
    assert abs(last_free - p_next) > 60.0  # untied, the window keeps its own power
