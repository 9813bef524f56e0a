"""The OMPL kinodynamic peers (ompl-kino:<Planner>): flyable paths in the Vana-Owen state space, bad input, no path.

Every returned path is re-checked by the independent :func:`ftastar.path.verify.check_flyable`
(dense point test of the inflated occupancy, Menger curvature, chord pitch).  OMPL plans on a
wall-clock budget, so results vary from run to run; the assertions hold for every successful run.
"""

import dataclasses
import json
import math

import numpy as np
import pytest

from contract import assert_contract, run_cli
from ftastar.errors import InputError
from ftastar.path.dubins3d.measure import menger_curvature
from ftastar.path.verify import check_flyable
from ftastar.planners import PlanningProblem, make_planner
from ftastar.planners.registry import describe_params, is_builtin, is_stochastic
from ftastar.world.scenario import scenario_from_dict
from ftastar.world.validity import segments_free
from ftastar.world.world import build_world

ompl = pytest.importorskip("ompl.base", reason="the optional 'ompl' package is not importable; OMPL tests skipped")


@pytest.fixture(scope="module")
def generated():
    """``ftastar generate --obstacles 20 --seed 3`` (120 x 120 x 60 m, px210)."""
    from ftastar.experiments.generator import generate
    from ftastar.pipeline import prepare

    g = generate({"obstacles": 20}, 3)
    setup = g.setup if g.setup is not None else prepare(g.scenario)
    return setup.problem


@pytest.fixture(scope="module")
def paper6():
    from ftastar.pipeline import prepare

    return prepare("paper-6").problem


def assert_flyable(pb: PlanningProblem, res, goal_heading: float | None = None):
    assert res.status == "found", res.message
    S = res.samples
    assert np.allclose(S[0], pb.start_m) and np.allclose(S[-1], pb.goal_m)
    step = np.linalg.norm(np.diff(S, axis=0), axis=1)
    assert step.max() <= 0.5 + 1e-9
    assert segments_free(pb.world.occupancy, np.ascontiguousarray(S[:-1]), np.ascontiguousarray(S[1:])).all()
    rho, pmax = pb.limits.turning_radius_m, pb.limits.max_pitch_rad
    fly = check_flyable(pb.world, S, rho, pmax)
    assert fly.ok, fly.message
    assert res.stats["flyable"] is True
    # the curve turns as tightly as allowed somewhere, so the curvature test is not vacuous
    assert fly.max_curvature_1_m > 0.5 / rho
    assert res.length_m >= float(np.linalg.norm(pb.goal_m - pb.start_m)) - 1e-6
    if goal_heading is not None:
        d = S[-1] - S[-2]
        chord = math.atan2(d[1], d[0])
        assert abs(math.remainder(chord - goal_heading, 2 * math.pi)) < 0.05
        assert abs(math.remainder(res.headings_rad[-1] - goal_heading, 2 * math.pi)) < 1e-6
        assert res.stats["goal_heading_given"] is True
    return fly


@pytest.mark.parametrize("name", ["RRT", "KPIECE1"])
def test_fast_peers_find_flyable_paths(generated, name):
    res = make_planner(f"ompl-kino:{name}", max_time_s=20).plan(generated)
    assert res.planner == f"ompl-kino:{name}"
    assert_flyable(generated, res)
    st = res.stats
    d = generated.goal_m - generated.start_m
    # a free end is offered 8 yaws, evenly spaced from the direct direction; the path leaves on one of them
    k = (st["start_heading_rad"] - math.atan2(d[1], d[0])) / (math.pi / 4)
    assert abs(k - round(k)) < 1e-9
    assert st["start_heading_rad"] == pytest.approx(res.headings_rad[0])
    assert st["goal_heading_given"] is False and st["start_heading_given"] is False
    assert st["ompl_status"] == "Exact solution" and st["vertices"] > 0
    assert res.pitch_rad is not None and np.abs(res.pitch_rad).max() <= generated.limits.max_pitch_rad + 1e-9


def test_goal_heading_is_honoured(generated):
    d = generated.goal_m - generated.start_m
    want = math.atan2(d[1], d[0]) + 0.5 * math.pi  # arrive across the direct line
    pb = dataclasses.replace(generated, goal_heading_rad=want, start_heading_rad=-math.pi / 4)
    res = make_planner("ompl-kino:RRT", max_time_s=20).plan(pb)
    assert_flyable(pb, res, goal_heading=want)
    assert res.headings_rad[0] == pytest.approx(-math.pi / 4)


def test_one_free_heading_is_the_direct_direction(generated):
    res = make_planner("ompl-kino:RRT", max_time_s=20, free_headings=1).plan(generated)
    d = generated.goal_m - generated.start_m
    assert res.stats["free_headings"] == 1
    assert res.found, res.message
    if res.found:
        assert res.headings_rad[0] == pytest.approx(math.atan2(d[1], d[0]))
        assert res.stats["goal_heading_rad"] == pytest.approx(math.atan2(d[1], d[0]))


def test_turning_radius_override_is_the_one_checked(generated):
    res = make_planner("ompl-kino:RRT", max_time_s=20, turning_radius_m=20.0, pitch_limit_deg=10.0).plan(generated)
    assert res.found, res.message
    assert res.stats["turning_radius_m"] == 20.0
    fly = check_flyable(generated.world, res.samples, 20.0, math.radians(10.0))
    assert fly.ok, fly.message
    # the vehicle's own, tighter limits are not what it planned with: its turns are wider
    assert fly.max_curvature_1_m <= 1.02 / 20.0


def test_samples_lie_on_the_vana_owen_curve():
    """OMPL's own interpolation bends the vertical profile beyond 1/rho; curve_samples does not."""
    from ompl import base as ob

    from ftastar.planners.ompl_vana_owen import curve_samples

    rho, pm = 8.0, 0.6
    space = ob.VanaOwenStateSpace(rho, pm)
    b = ob.RealVectorBounds(3)
    for a in range(3):
        b.setLow(a, 0.0)
        b.setHigh(a, 200.0)
    space.setBounds(b)
    a_, b_ = space.allocState(), space.allocState()
    for s, p, yaw, pitch in ((a_, (50, 50, 50), 0.0, -0.3), (b_, (90, 60, 62), 0.8, 0.2)):
        for k in range(3):
            s[k] = float(p[k])
        s.setYaw(yaw)
        s.setPitch(pitch)
    S, info = curve_samples(space, [a_, b_], 0.25)
    assert info["fallback_motions"] == 0
    assert np.allclose(S[0, :3], (50, 50, 50)) and np.allclose(S[-1, :3], (90, 60, 62))
    length = float(np.linalg.norm(np.diff(S[:, :3], axis=0), axis=1).sum())
    assert length == pytest.approx(space.distance(a_, b_), rel=2e-3)
    assert menger_curvature(S[:, :3]).max() <= 1.005 / rho
    # the chords climb as the states' pitch says
    d = np.diff(S[:, :3], axis=0)
    chord_pitch = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    assert np.abs(chord_pitch - 0.5 * (S[1:, 4] + S[:-1, 4])).max() < 0.01
    # OMPL's own points at the same parameters: off the curve, too tight
    tmp = space.allocState()
    raw = []
    for t in np.linspace(0, 1, len(S)):
        space.interpolate(a_, b_, float(t), tmp)
        raw.append((tmp[0], tmp[1], tmp[2]))
    assert menger_curvature(np.array(raw)).max() > 1.02 / rho  # check_flyable (tol 2 %) would refuse them
    assert info["stray_m"] > 0.1


def test_walled_off_goal_is_a_budget_stop_not_a_crash():
    sc = scenario_from_dict({"name": "wall", "world": {"size": [40, 40, 40], "resolution": 1.0, "obstacles": [
        {"type": "box", "min": [-1, -1, 18], "max": [41, 41, 22]}]}, "start": [5, 5, 5], "goal": [35, 35, 35]})
    w = build_world(sc.world, vehicle_radius_m=0.5, safety_margin_m=1.0)
    pb = PlanningProblem(w, sc.start, sc.goal)
    res = make_planner("ompl-kino:RRT", max_time_s=0.5).plan(pb)
    assert res.status == "limit"
    assert "no exact solution within 0.5 s" in res.message and "not a proof" in res.message
    assert len(res.samples) == 0


@pytest.mark.parametrize("name,params,field", [
    ("ompl-kino:NoSuchPlanner", {}, "planner"),
    ("ompl-kino:RRTstar", {"max_time_s": 0}, "planner.max_time_s"),
    ("ompl-kino:RRTstar", {"max_time_s": -1.0}, "planner.max_time_s"),
    ("ompl-kino:RRTstar", {"turning_radius_m": 0.0}, "planner.turning_radius_m"),
    ("ompl-kino:RRTstar", {"turning_radius_m": -3.0}, "planner.turning_radius_m"),
    ("ompl-kino:RRTstar", {"pitch_limit_deg": 90.0}, "planner.pitch_limit_deg"),
    ("ompl-kino:RRTstar", {"lam": -1.0}, "planner.lam"),
    ("ompl-kino:RRTstar", {"free_headings": 0}, "planner.free_headings"),
    ("ompl-kino:RRTstar", {"no_such_setting": 1}, "planner.no_such_setting"),
    ("ompl-kino:BITstar", {"range_m": 10.0}, "planner.range_m"),
    ("ompl-kino:RRTstar", {"field": {"sigma_m": -1.0}}, "planner.field.sigma_m"),
])
def test_bad_input_names_the_field(name, params, field):
    with pytest.raises(InputError) as err:
        make_planner(name, **params)
    assert err.value.field == field


def test_vehicle_turning_radius_must_be_positive(generated):
    pb = dataclasses.replace(generated, limits=dataclasses.replace(generated.limits, turning_radius_m=0.0))
    with pytest.raises(InputError) as err:
        make_planner("ompl-kino:RRT", max_time_s=1).plan(pb)
    assert err.value.field == "vehicle.turning_radius_m"


def test_registry_routes_the_prefix():
    assert is_stochastic("ompl-kino:RRTstar") and is_builtin("ompl-kino:BITstar")
    text = describe_params("ompl-kino:BITstar")
    assert "Vana-Owen" in text and "max_time_s" in text and "ompl-kino:RRTstar" in text and "SST" in text
    with pytest.raises(InputError) as err:
        describe_params("ompl-kino:SST")
    assert "SST" in str(err.value)
    with pytest.raises(InputError) as err:
        make_planner("no-such-planner")
    assert "ompl-kino:<Name>" in str(err.value)


def test_cli_plan_json():
    proc = run_cli(["plan", "paper-6", "--planner", "ompl-kino:RRTstar", "--param", "max_time_s=5", "--json"])
    assert proc.returncode in (0, 3), proc.stderr.decode()[-500:]
    out = json.loads(proc.stdout)
    assert out["planner"] == "ompl-kino:RRTstar"
    assert out["status"] in ("found", "limit")
    assert out["stats"]["turning_radius_m"] == pytest.approx(8.0977, abs=1e-3) and out["stats"]["lam"] == 1.0
    if out["status"] == "found":
        assert proc.returncode == 0 and out["stats"]["flyable"] is True
    else:
        assert proc.returncode == 3 and "budget stop" in out["message"]


@pytest.mark.parametrize("args,names", [
    (["--planner", "ompl-kino:SST"], "planner"),
    (["--planner", "ompl-kino:RRTstar", "--param", "max_time_s=0"], "max_time_s"),
    (["--planner", "ompl-kino:RRTstar", "--param", "turning_radius_m=-1"], "turning_radius_m"),
])
def test_cli_bad_input_contract(args, names):
    assert_contract(run_cli(["plan", "paper-6", *args]), code=2, names=names)


# ------------------------------------------------------------------ the optimising peers (slow)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["RRTstar", "BITstar"])
def test_optimising_peers_find_flyable_paths(generated, name):
    # a Vana-Owen distance costs ~100 us, so these manage only tens of iterations per second: a
    # budget stop is possible (skipped, said so); every path they do return must be flyable
    res = make_planner(f"ompl-kino:{name}", max_time_s=8).plan(generated)
    if res.status == "limit":
        pytest.skip(f"{name}: no solution within the 8 s budget this run ({res.message})")
    assert_flyable(generated, res)
    assert res.stats["ompl_cost"] >= res.stats["ompl_length_m"]  # the clearance term is not negative


@pytest.mark.slow
def test_paper6_kpiece(paper6):
    res = make_planner("ompl-kino:KPIECE1", max_time_s=5).plan(paper6)
    assert_flyable(paper6, res)
