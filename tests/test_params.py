"""Declared planner parameters: every one settable, every bad value refused by name, nothing silently ignored."""

import json
import math

import numpy as np
import pytest

import ftastar
from ftastar.errors import InputError
from ftastar.planners import PlanningProblem, make_planner, planner_names
from ftastar.planners.registry import describe_params, planner_class

SMALL = {"name": "small", "world": {"size": [120, 100, 60], "resolution": 2.0,
                                     "obstacles": [{"type": "sphere", "center": [60, 50, 30], "radius": 12}]},
         "start": [10, 10, 10], "goal": [110, 90, 50]}


def _bad_values(p):
    """Values of the wrong type or out of range for a declared parameter."""
    if p.kind == "bool":
        return [1, "yes", 0.5]
    if p.kind == "str":
        return [3, "no-such-choice"]
    if p.kind == "mapping":
        return [3, [1, 2], {"no_such_key": 1}]
    out = [True, "abc", math.inf, math.nan, "1e400", [1, 2]]
    if p.kind == "int":
        out.append(1.5)
    if p.lo is not None:
        out.append(p.lo - 1.0 if not p.lo_open else p.lo)
    if p.hi is not None:
        out.append(p.hi + 1.0 if not p.hi_open else p.hi)
    return out


BUILTIN = planner_names()  # collected before any test registers a plugin
CASES = [(name, p) for name in BUILTIN for p in planner_class(name).params]


def test_every_builtin_planner_declares_documented_parameters():
    from ftastar.planners.registry import is_builtin

    for name in [n for n in planner_names() if is_builtin(n)]:
        cls = planner_class(name)
        assert len(cls.params.names()) > 0, name
        for p in cls.params:
            assert p.doc and len(p.doc.splitlines()) == 1, (name, p.name)
        text = describe_params(name)
        for p in cls.params:
            assert p.name in text


@pytest.mark.parametrize(("planner", "param"), CASES, ids=[f"{n}.{p.name}" for n, p in CASES])
def test_every_parameter_is_settable_and_refuses_bad_values(planner, param):
    pl = make_planner(planner, **{param.name: param.default})
    assert param.name in pl.given
    if param.kind != "mapping":
        assert pl.config[param.name] == param.default and getattr(pl, param.name) == param.default
    for bad in _bad_values(param):
        with pytest.raises(InputError) as err:
            make_planner(planner, **{param.name: bad})
        assert f"planner.{param.name}" in str(err.value), (bad, str(err.value))


@pytest.mark.parametrize("planner", BUILTIN)
def test_unknown_parameter_is_refused_by_name(planner):
    with pytest.raises(InputError, match=r"planner\.warp_speed: unknown parameter; allowed: "):
        make_planner(planner, warp_speed=3)


def test_yaml_forms_of_numbers_are_accepted_and_overflow_is_not():
    # YAML 1.1 reads 1e5 as a string; 1e400 overflows to infinity
    assert make_planner("astar", max_expansions="1e5").max_expansions == 100000
    assert make_planner("astar", heuristic_weight="1.5").heuristic_weight == 1.5
    with pytest.raises(InputError, match="max_expansions"):
        make_planner("astar", max_expansions="1e400")
    with pytest.raises(InputError, match=r"heuristic_weight.*inf"):
        make_planner("astar", heuristic_weight=float("inf"))


def test_improved_ft_astar_takes_its_search_parameters_and_keeps_its_fallback():
    # the paper-mode search parameters, the risk-mode ones (used by the fallback) and the shared ones
    pl = make_planner("improved-ft-astar", amplitude=5, w_dist=0.1, weights={"alpha_0": 3.0}, lam=2.0,
                      field={"sigma_m": 6.0}, max_expansions=10**7)
    assert pl.fallback is True  # giving search parameters no longer switches the fallback off
    assert pl.searcher.amplitude == 5 and pl.searcher.w_dist == 0.1 and pl.searcher.schedule.alpha_0 == 3.0
    assert pl.risk_searcher.lam == 2.0 and pl.risk_searcher.field_params.sigma_m == 6.0
    with pytest.raises(InputError, match=r"planner\.amplitude: not used when search is 'risk'"):
        make_planner("improved-ft-astar", search="risk", amplitude=5)
    with pytest.raises(InputError, match=r"planner\.lam: not used when search is 'paper' and fallback is off"):
        make_planner("improved-ft-astar", fallback=False, lam=2.0)


def test_field_amplitude_is_refused_not_ignored():
    for name in ("ft-astar", "ft-astar-risk", "improved-ft-astar"):
        with pytest.raises(InputError, match=r"planner\.field\.amplitude: unknown parameter"):
            make_planner(name, field={"amplitude": 50})


@pytest.fixture(scope="module")
def small_setup():
    return ftastar.prepare(ftastar.scenario_from_dict(SMALL))


def test_parameters_are_honoured(small_setup):
    base = ftastar.plan(small_setup, "ft-astar")
    strong = ftastar.plan(small_setup, "ft-astar", amplitude=40)
    wide = ftastar.plan(small_setup, "ft-astar-risk", field={"sigma_m": 9.0})
    assert base.found and strong.found and wide.found
    assert strong.result.stats["amplitude"] == 40
    # a stronger potential keeps the path further from the sphere
    assert strong.metrics["min_clearance_m"] >= base.metrics["min_clearance_m"]
    assert strong.result.stats["grid_cost"] != pytest.approx(base.result.stats["grid_cost"])
    assert wide.result.stats["field"]["sigma_m"] == 9.0
    assert wide.result.stats["sigma_eff_m"] > ftastar.plan(small_setup, "ft-astar-risk").result.stats["sigma_eff_m"]


def test_fallback_runs_with_search_parameters_given(small_setup):
    # an impossible turning radius: the paper path cannot be smoothed, so the fallback must run
    res = make_planner("improved-ft-astar", amplitude=10, turning_radius_m=400.0,
                       kinodynamic_fallback=False).plan(small_setup.problem)
    assert res.status == "failed"
    assert "paper_search_failure" in res.stats and "risk-weighted fallback" in res.message
    # the kinodynamic fallback then searches the vehicle's own state space, and reports why it too found nothing
    res = make_planner("improved-ft-astar", amplitude=10, turning_radius_m=400.0,
                       kinodynamic_max_time_s=20.0).plan(small_setup.problem)
    assert res.status in ("no_path", "limit") and res.stats["search_used"] == "hybrid"
    assert "risk-weighted fallback" in res.message and "kinodynamic fallback (hybrid-ft-astar)" in res.message
    off = make_planner("improved-ft-astar", amplitude=10, turning_radius_m=400.0, fallback=False)
    assert "paper_search_failure" not in off.plan(small_setup.problem).stats


@pytest.mark.parametrize("planner", ["astar", "ft-astar", "ft-astar-risk", "improved-ft-astar", "hybrid-ft-astar",
                                     "rrt", "eaco"])
def test_results_carry_only_json_stats(small_setup, planner):
    params = {"max_iterations": 20} if planner == "eaco" else {}
    res = make_planner(planner, **params).plan(small_setup.problem)
    assert res.found, res.message
    text = json.dumps(res.stats)  # raises on arrays and other non-JSON values
    assert len(text) < 100_000 and not any(isinstance(v, np.ndarray) for v in res.stats.values())


def test_the_safety_field_is_cached_by_the_world_and_released(small_setup):
    from ftastar.fields import SafetyFieldParams, safety_field

    w, m = small_setup.world, small_setup.problem.motion
    f1 = safety_field(w, SafetyFieldParams(), m)
    assert safety_field(w, SafetyFieldParams(), m) is f1 and w.caches.safety_field is f1
    f2 = safety_field(w, SafetyFieldParams(sigma_m=3.0), m)
    assert f2 is not f1 and w.caches.safety_field is f2  # one field per world at a time
    w.caches.clear()
    assert w.caches.safety_field is None


@pytest.mark.parametrize("planner", ["astar", "ft-astar", "ft-astar-risk", "improved-ft-astar", "hybrid-ft-astar",
                                     "rrt", "rrt-star", "aco", "eaco", "ompl:RRTstar"])
def test_start_equal_to_goal_is_a_zero_length_plan(small_setup, planner):
    p = small_setup.problem
    prob = PlanningProblem(p.world, p.start_m, p.start_m.copy(), p.limits)
    res = make_planner(planner).plan(prob)
    assert res.found and res.length_m == 0.0, res.message
    assert np.allclose(res.samples, p.start_m)


@pytest.mark.slow
def test_eq19_sigma_matches_decision_d7():
    """D7: sigma' = sigma (1 + k_v V + k_a ||(T_u/m_u, T_v/m_v, T_w/m_w)|| + k_tau (X_u V + X_uu V^2)).

    Computed here from the vehicle's parameters independently of the code's derived limits.
    """
    setup = ftastar.prepare("paper-10")
    v = setup.vehicle
    V = v.cruise_speed_m_s
    acc = math.sqrt((v.T_u_max / (v.mass_kg + v.X_udot)) ** 2 + (v.T_v_max / (v.mass_kg + v.Y_vdot)) ** 2
                    + (v.T_w_max / (v.mass_kg + v.Z_wdot)) ** 2)
    thrust = v.X_u * V + v.X_uu * V * V
    sigma = 5.0 * (1 + 0.4 * V + 0.5 * acc + 0.005 * thrust)
    res = make_planner("ft-astar-risk", max_expansions=1).plan(setup.problem)
    assert res.stats["sigma_eff_m"] == pytest.approx(sigma, rel=1e-9)
    # the numbers D7 quotes
    assert acc == pytest.approx(3.31, abs=0.01)
    assert v.T_w_max / (v.mass_kg + v.Z_wdot) == pytest.approx(3.29, abs=0.01)
    assert sigma == pytest.approx(15.55, abs=0.01)


def test_the_shortest_library_use_is_three_lines():
    import ftastar as f

    plan = f.plan(SMALL, planner="astar")
    assert plan.found and plan.length_m > 0 and plan.waypoints_m.shape[1] == 3
    assert json.dumps(plan.to_dict(), allow_nan=False)
    flight = f.track(SMALL, planner="improved-ft-astar")
    assert flight.plan.found and flight.reached_goal
    assert set(f.__all__) >= {"plan", "track", "load_scenario", "scenario_from_dict", "Plan", "InputError"}


def test_parameters_reach_the_planner_from_scenario_and_sweep_grid():
    from ftastar.experiments.sweep import expand_runs, spec_from_dict
    from ftastar.pipeline import planner_for

    sc = ftastar.scenario_from_dict({**SMALL, "planner": {"name": "improved-ft-astar", "amplitude": 5,
                                                          "field": {"sigma_m": 7.0}}})
    setup = ftastar.prepare(sc)
    pl = planner_for(setup)
    assert pl.amplitude == 5 and pl.searcher.field_params.sigma_m == 7.0
    spec = spec_from_dict({"scenarios": [{"bundled": "paper-6"}],
                           "planners": [{"name": "improved-ft-astar", "grid": {"amplitude": [5, 20]}}]})
    runs = expand_runs(spec)
    assert sorted(r.params["amplitude"] for r in runs) == [5, 20]
    bad = spec_from_dict({"scenarios": [{"bundled": "paper-6"}],
                          "planners": [{"name": "improved-ft-astar", "grid": {"amplitude": [5, -1]}}]})
    with pytest.raises(InputError, match="amplitude"):
        expand_runs(bad)


@pytest.mark.parametrize("planner", [*BUILTIN, "ompl:RRTstar"])
def test_help_params_lists_every_parameter(planner):
    from contract import run_cli

    proc = run_cli(["plan", "paper-6", "--planner", planner, "--help-params"])
    assert proc.returncode == 0, proc.stderr.decode()
    out = proc.stdout.decode()
    names = (planner_class(planner).params.names() if not planner.startswith("ompl:")
             else ["max_time_s", "range_m", "seed", "simplify", "goal_bias"])
    for n in names:
        assert n in out, (planner, n)


@pytest.mark.slow
def test_cli_sets_improved_search_parameters_and_names_bad_ones():
    from contract import assert_contract, run_cli

    ok = run_cli(["plan", "paper-6", "--planner", "improved-ft-astar", "--param", "amplitude=5", "--json"])
    assert ok.returncode == 0, ok.stderr.decode()
    assert json.loads(ok.stdout)["stats"]["amplitude"] == 5
    for arg, name in (("amplitude=-5", "planner.amplitude"), ("warp=1", "planner.warp"),
                      ("heuristic_weight=.inf", "planner.heuristic_weight"), ("max_expansions=true", "max_expansions"),
                      ("max_expansions=1e400", "max_expansions"), ("max_expansions=-1", "max_expansions")):
        assert_contract(run_cli(["plan", "paper-6", "--planner", "improved-ft-astar", "--param", arg]), 2, name)


def test_plain_plugin_planners_keep_a_checked_signature():
    """A user's planner registered without a ParamSet: unknown names are InputError, not a TypeError."""
    from ftastar.planners.registry import is_stochastic, register

    @register("test-plain-plugin")
    class Plain:
        def __init__(self, seed: int = 0, width: float = 1.0):
            self.seed, self.width = seed, width

        def plan(self, problem):  # pragma: no cover - not called
            raise NotImplementedError

    assert make_planner("test-plain-plugin", width=2.0).width == 2.0
    assert is_stochastic("test-plain-plugin")
    assert "width" in describe_params("test-plain-plugin")
    with pytest.raises(InputError, match=r"planner\.height: unknown parameter; allowed: seed, width"):
        make_planner("test-plain-plugin", height=1)
