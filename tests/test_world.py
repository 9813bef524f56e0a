"""World building, scenario validation and bad input."""


import numpy as np
import pytest

from ftastar.errors import InputError
from ftastar.world.grid import VoxelGrid
from ftastar.world.obstacles import Box, Cylinder, Ellipsoid, Sphere
from ftastar.world.scenario import bundled_names, load_scenario, scenario_from_dict
from ftastar.world.world import build_world


def base(**over):
    d = {"name": "t", "world": {"size": [40, 30, 20], "resolution": 1.0,
                                "obstacles": [{"type": "sphere", "center": [20, 15, 10], "radius": 5}]},
         "start": [2, 2, 2], "goal": [38, 28, 18]}
    for k, v in over.items():
        cur = d
        keys = k.split(".")
        for kk in keys[:-1]:
            cur = cur[kk]
        cur[keys[-1]] = v
    return d


def test_grid_convention_round_trip():
    g = VoxelGrid.from_size((10, 8, 6), (1.0, 0.5, 2.0), origin_m=(-5, 0, 10))
    assert g.shape == (10, 16, 3)
    ijk = np.array([[0, 0, 0], [9, 15, 2], [3, 7, 1]])
    c = g.voxel_to_world(ijk)
    assert (g.world_to_voxel(c) == ijk).all()
    assert np.allclose(c[0], [-4.5, 0.25, 11.0])
    flat = g.padded_flat_index(ijk)
    assert (g.padded_flat_to_voxel(flat) == ijk).all()


@pytest.mark.parametrize("ob", [
    Sphere((5.0, 5.0, 5.0), 3.0),
    Box((2.0, 3.0, 1.0), (8.0, 6.0, 9.0)),
    Cylinder((5.0, 4.0), 2.5, 1.0, 7.0),
    Ellipsoid((5.0, 5.0, 5.0), (4.0, 2.0, 3.0)),
])
def test_signed_distance_is_exact_outside(ob):
    """Distance of outside points equals the distance to a dense sampling of the surface."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(0)
    P = rng.uniform(-3, 13, size=(4000, 3))
    d = ob.signed_distance(P[:, 0], P[:, 1], P[:, 2])
    # surface points: points whose |sd| is tiny, found by projecting a fine lattice
    g = np.linspace(-1, 11, 161)
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    sd = ob.signed_distance(X, Y, Z)
    inside = sd <= 0
    # boundary lattice points: inside with an outside neighbour
    edge = inside & ~(np.roll(inside, 1, 0) & np.roll(inside, -1, 0) & np.roll(inside, 1, 1)
                      & np.roll(inside, -1, 1) & np.roll(inside, 1, 2) & np.roll(inside, -1, 2))
    surf = np.stack([X[edge], Y[edge], Z[edge]], 1)
    dq, _ = cKDTree(surf).query(P)
    out = d > 0.3
    assert np.all(np.abs(d[out] - dq[out]) < 0.1)  # lattice spacing 0.075 m
    assert np.all((d < 0) == (ob.signed_distance(P[:, 0], P[:, 1], P[:, 2]) < 0))


def test_rasterize_matches_point_test_and_inflation_guarantee():
    sc = scenario_from_dict(base())
    w = build_world(sc.world, vehicle_radius_m=0.5, safety_margin_m=0.5, conservative=True)
    raw = VoxelGrid.interior(w.blocked_raw).astype(bool)
    c = w.grid.voxel_to_world(np.argwhere(np.ones(w.grid.shape, bool)))
    inside = (np.linalg.norm(c - [20, 15, 10], axis=1) <= 5).reshape(w.grid.shape)
    assert (raw == inside).all()
    # every point of every free voxel is at least radius + margin from the sphere surface
    free = np.argwhere(VoxelGrid.interior(w.blocked) == 0)
    rng = np.random.default_rng(1)
    pts = w.grid.origin + (free + rng.random(free.shape)) * w.grid.resolution
    assert w.clearance(pts).min() >= 1.0 - 1e-9
    assert w.inflation_m == pytest.approx(1.0 + w.grid.voxel_half_diagonal_m)


def test_bundled_scenarios_load():
    names = bundled_names()
    for n in ("paper-6", "paper-8", "paper-10"):
        assert n in names
        sc = load_scenario(n)
        assert sc.world.size == (400, 400, 400) and sc.start == (20, 20, 20) and sc.goal == (380, 380, 380)
    counts = [len(load_scenario(f"paper-{n}").world.obstacles) for n in (6, 8, 10)]
    assert counts == [6, 8, 10]
    kinds = {o.type for o in load_scenario("paper-6").world.obstacles}
    assert kinds == {"sphere", "box", "cylinder", "ellipsoid"}


@pytest.mark.parametrize("over,field,words", [
    ({"world.obstacles": [{"type": "pyramid", "center": [1, 1, 1]}]}, "world.obstacles[0]", "unknown obstacle type"),
    ({"world.obstacles": [{"type": "sphere", "center": [1, 1, 1], "radius": -3}]}, "world.obstacles[0].radius", "greater than 0"),
    ({"world.resolution": 0}, "world.resolution", "> 0"),
    ({"world.size": [40, -1, 20]}, "world.size", "> 0"),
    ({"world.colour": "blue"}, "world.colour", "unknown key"),
    ({"start": [1, float("nan"), 1]}, "start", "finite"),
    ({"world.obstacles": [{"type": "box", "min": [5, 5, 5], "max": [4, 9, 9]}]}, "world.obstacles[0]", "max must exceed min"),
])
def test_bad_scenarios_name_the_field(over, field, words):
    with pytest.raises(InputError) as e:
        scenario_from_dict(base(**over))
    assert e.value.field == field, str(e.value)
    assert words in e.value.problem


def test_endpoint_errors_say_why_and_how_far():
    from ftastar.pipeline import prepare

    sc = scenario_from_dict(base(start=[20, 15, 10]))
    with pytest.raises(InputError) as e:
        prepare(sc)
    assert e.value.field == "start" and "inside an obstacle" in e.value.problem and "nearest free voxel" in e.value.problem
    sc = scenario_from_dict(base(goal=[50, 10, 10]))
    with pytest.raises(InputError) as e:
        prepare(sc)
    assert e.value.field == "goal" and "outside the world box" in e.value.problem


def test_world_too_large_is_refused_before_allocating():
    sc = scenario_from_dict(base(**{"world.size": [100000, 100000, 1000]}))
    with pytest.raises(InputError) as e:
        build_world(sc.world)
    assert e.value.field == "world.resolution" and "GiB" in e.value.problem


def test_malformed_movingai_files_report_line(tmp_path):
    from ftastar.world.movingai import read_3dmap, read_3dscen

    p = tmp_path / "m.3dmap"
    p.write_text("voxel 4 4 4\n1 1 1\n2 x 2\n")
    with pytest.raises(InputError) as e:
        read_3dmap(p)
    assert e.value.field.endswith(":3")
    p.write_text("voxel 4 4 4\n1 1 9\n")
    with pytest.raises(InputError) as e:
        read_3dmap(p)
    assert e.value.field.endswith(":2") and "outside" in e.value.problem
    s = tmp_path / "s.3dscen"
    s.write_text("version 1\nm.3dmap\n0 0 0 1 1 1 1.7\n")
    with pytest.raises(InputError) as e:
        read_3dscen(s)
    assert e.value.field.endswith(":3")


def test_voxel_map_world_and_clearance(tmp_path):
    p = tmp_path / "m.3dmap"
    p.write_text("voxel 10 10 10\n" + "".join(f"5 {j} {k}\n" for j in range(10) for k in range(9)))
    sc = scenario_from_dict({"name": "v", "world": {"voxel_map": str(p)}, "start": [1.5, 1.5, 1.5], "goal": [8.5, 8.5, 1.5]})
    w = build_world(sc.world)
    assert w.grid.shape == (10, 10, 10)
    # distance from (2.5, 3.5, 3.5) to the wall's face at x = 5 is 2.5 m
    assert w.clearance([[2.5, 3.5, 3.5]])[0] == pytest.approx(2.5)


# ------------------------------------------------------------------ obstacles describe themselves
OBSTACLE_SPECS = [
    {"type": "sphere", "center": [5.0, 5.0, 5.0], "radius": 3.0},
    {"type": "box", "min": [2.0, 3.0, 1.0], "max": [8.0, 6.0, 9.0]},
    {"type": "cylinder", "center": [5.0, 4.0], "radius": 2.5, "z_min": 1.0, "z_max": 7.0},
    {"type": "ellipsoid", "center": [5.0, 5.0, 5.0], "radii": [4.0, 2.0, 3.0]},
]


@pytest.mark.parametrize("spec", OBSTACLE_SPECS, ids=[s["type"] for s in OBSTACLE_SPECS])
def test_obstacle_round_trips_through_its_spec(spec):
    from ftastar.world.obstacles import obstacle_from_spec

    ob = obstacle_from_spec(spec)
    assert ob.kind == spec["type"]
    assert ob.to_spec() == spec
    # the pydantic scenario entry gives the same primitive
    sc = scenario_from_dict(base(**{"world.obstacles": [spec]}))
    assert obstacle_from_spec(sc.world.obstacles[0]) == ob
    assert build_world(sc.world).obstacles == [ob]


@pytest.mark.parametrize("spec", OBSTACLE_SPECS, ids=[s["type"] for s in OBSTACLE_SPECS])
def test_obstacle_volume_matches_its_voxel_count(spec):
    from ftastar.world.obstacles import obstacle_from_spec

    ob = obstacle_from_spec(spec)
    g = VoxelGrid.from_size((12, 12, 12), 0.05)
    xs, ys, zs = (g.axis_centres(a)[tuple(slice(None) if b == a else None for b in range(3))] for a in range(3))
    counted = float(np.count_nonzero(ob.signed_distance(xs, ys, zs) <= 0)) * 0.05**3
    assert ob.volume_m3() == pytest.approx(counted, rel=0.01)


@pytest.mark.parametrize("spec", OBSTACLE_SPECS, ids=[s["type"] for s in OBSTACLE_SPECS])
def test_obstacle_mesh_lies_on_its_surface_and_description_names_it(spec):
    from ftastar.world.obstacles import obstacle_from_spec

    ob = obstacle_from_spec(spec)
    V, T = ob.mesh()
    assert T.min() >= 0 and T.max() < len(V) and T.shape[1] == 3
    on_surface = np.abs(ob.signed_distance(V[:, 0], V[:, 1], V[:, 2]))
    assert on_surface.max() < 1e-6
    text = ob.describe()
    assert text.startswith(spec["type"]) and "\n" not in text


def test_unknown_obstacle_type_names_the_field():
    from ftastar.world.obstacles import obstacle_from_spec

    with pytest.raises(InputError) as e:
        obstacle_from_spec({"type": "torus"})
    assert e.value.field == "world.obstacles" and "sphere" in e.value.problem


# ------------------------------------------------------------------ generated worlds are a contract
#: SHA-256 of the generated scenario YAML (GENERATOR_VERSION 1). Sweeps key their rows on generated
#: worlds, so the same seed must keep giving the same world; a deliberate change bumps
#: GENERATOR_VERSION and these hashes together. (Measured equal on the code before the obstacles
#: took over the generator's per-kind switches, commit aeff740.)
GEN_CASES = [
    (0, {"check": "endpoints"}, "6f580bcf01a7e65217d27733ccb42441012f0ea374dd49719dd0a61fb212b1ab"),
    (1, {"density": 0.05, "check": "endpoints"}, "d56c8013cbf9fc3789cc3b13918e040276a417ef2183f725a0fe1ea6242cef31"),
    (7, {"obstacles": 20, "clutter": 0.5, "check": "endpoints"},
     "572df9befbb61867c1b88a39fada6a1b21826f4766cae82af6aebfd7b574230a"),
    (3, {"size": [80, 60, 40], "shapes": {"cylinder": 2, "box": 1}, "check": "endpoints"},
     "62227f4a383904a6d26a3ff881cc31d4e3a92600c994e1aa6bb76975f77399df"),
]


@pytest.mark.parametrize(("seed", "params", "sha256"), GEN_CASES)
def test_generated_worlds_are_reproducible_across_versions(seed, params, sha256):
    import hashlib

    from ftastar.experiments.generator import GENERATOR_VERSION, generate_scenario, scenario_yaml

    assert GENERATOR_VERSION == 1, "a new generator version needs new reference hashes"
    text = scenario_yaml(generate_scenario(params, seed))
    assert hashlib.sha256(text.encode()).hexdigest() == sha256
