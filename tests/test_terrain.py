"""Seabed terrain: loaders, occupancy with a safe altitude, the juan-de-fuca scenario, bad input.

The oracles are independent of ``ftastar.world.terrain``: scipy's
RegularGridInterpolator on the raw arrays, and pyproj with the documented
azimuthal-equidistant projection (docs/terrain.md).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from ftastar.errors import InputError
from ftastar.world.scenario import TerrainSpec, WorldSpec, load_scenario, scenario_from_dict
from ftastar.world.terrain import load_bathymetry, read_source, terrain_grid
from ftastar.world.world import build_world

# ------------------------------------------------------------------ synthetic data
LON = np.linspace(-124.0, -123.0, 26)  # 0.04 deg
LAT = np.linspace(48.0, 48.5, 21)  # 0.025 deg


def _elev_rows(lon=LON, lat=LAT):
    """Elevation (rows = lat, cols = lon): a sloped, bumpy basin, metres."""
    LO, LA = np.meshgrid(lon, lat)
    return -150.0 - 80.0 * (LO + 124.0) + 40.0 * np.sin(9 * LO) * np.cos(13 * LA)


def _spec(source, **kw) -> TerrainSpec:
    return TerrainSpec(source=str(source), **kw)


def _write_nc(path, var="elevation", lat=LAT, lon=LON, rows=None):
    import xarray as xr

    rows = _elev_rows(lon, lat) if rows is None else rows
    ds = xr.Dataset({var: (("lat", "lon"), rows)}, coords={"lat": lat, "lon": lon})
    ds["lat"].attrs["units"] = "degrees_north"
    ds["lon"].attrs["units"] = "degrees_east"
    for engine in ("netcdf4", "h5netcdf", "scipy"):  # whichever netCDF backend this machine has
        try:
            ds.to_netcdf(path, engine=engine)
            return path
        except (ImportError, ValueError):
            continue
    pytest.skip("no netCDF writer available")


def _write_tif(path):
    import rasterio
    from rasterio.transform import from_origin

    dlon, dlat = LON[1] - LON[0], LAT[1] - LAT[0]
    rows = _elev_rows()[::-1]  # north-up raster: first row is the northernmost
    tr = from_origin(LON[0] - dlon / 2, LAT[-1] + dlat / 2, dlon, dlat)
    with rasterio.open(path, "w", driver="GTiff", height=rows.shape[0], width=rows.shape[1], count=1,
                       dtype="float64", crs="EPSG:4326", transform=tr) as dst:
        dst.write(rows, 1)
    return path


@pytest.fixture(scope="module")
def geo_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("geo")
    np.savez(d / "grid.npz", elevation=_elev_rows(), lat=LAT, lon=LON)
    return {"nc": _write_nc(d / "grid.nc"), "tif": _write_tif(d / "grid.tif"), "npz": d / "grid.npz"}


@pytest.mark.parametrize("fmt", ["nc", "tif", "npz"])
def test_geographic_loaders_read_the_same_values(geo_files, fmt):
    src = read_source(_spec(geo_files[fmt]))
    assert src.geographic
    np.testing.assert_allclose(src.u, LON, atol=1e-9)
    np.testing.assert_allclose(src.v, LAT, atol=1e-9)
    np.testing.assert_allclose(src.values, _elev_rows().T, atol=1e-9)  # indexed [lon, lat]
    region = (-123.9, -123.1, 48.05, 48.45)
    b = load_bathymetry(_spec(geo_files[fmt], region=region), (500.0, 500.0))
    # known points: data nodes inside the region, located through the local frame
    lon_q, lat_q = np.meshgrid(LON[3:-3:4], LAT[3:-3:4], indexing="ij")
    x, y = b.from_latlon(lat_q.ravel(), lon_q.ravel())
    np.testing.assert_allclose(b.reference(x, y), _elev_rows().T[3:-3:4, 3:-3:4].ravel(), atol=1e-6)
    # the resampled metric grid matches scipy on the raw lon/lat grid at its nodes
    oracle = RegularGridInterpolator((LAT, LON), _elev_rows())
    lat_n, lon_n = b.to_latlon(*np.meshgrid(b.x_m, b.y_m, indexing="ij"))
    np.testing.assert_allclose(b.elevation_m, oracle(np.stack([lat_n, lon_n], -1)), atol=1e-6)
    assert np.all(np.diff(b.x_m) > 0) and np.all(np.diff(b.y_m) > 0)
    assert b.elevation_m.shape == (len(b.x_m), len(b.y_m))


def test_metric_npz_and_npy_agree(tmp_path):
    rows = np.add.outer(np.arange(30) * -2.0, np.arange(40) * -1.0) - 50.0  # (ny=30, nx=40)
    np.save(tmp_path / "e.npy", rows)
    np.savez(tmp_path / "e.npz", elevation=rows, x_m=np.arange(40) * 25.0, y_m=np.arange(30) * 25.0)
    a = load_bathymetry(_spec(tmp_path / "e.npy", cell_size_m=25.0), (30.0, 30.0))
    b = load_bathymetry(_spec(tmp_path / "e.npz"), (30.0, 30.0))
    np.testing.assert_allclose(a.elevation_m, b.elevation_m)
    # planar data: elevation = -50 - y/12.5 - x/25 exactly
    X, Y = np.meshgrid(a.x_m, a.y_m, indexing="ij")
    np.testing.assert_allclose(a.elevation_m, -50.0 - Y / 12.5 - X / 25.0, atol=1e-9)
    assert not a.has_latlon
    with pytest.raises(InputError, match="cell_size_m"):
        load_bathymetry(_spec(tmp_path / "e.npy"), (30.0, 30.0))


def test_topobathy_sample_and_its_coast_fill():
    from matplotlib import cbook

    d = cbook.get_sample_data("topobathy.npz")
    topo = np.asarray(d["topo"], float)
    src = read_source(_spec("topobathy"))
    assert topo.shape == (91, 120) and src.values.shape == (120, 91)  # file (lat, lon) -> [lon, lat]
    np.testing.assert_allclose(src.u, np.asarray(d["longitude"], float) - 360.0)
    np.testing.assert_allclose(src.values, topo.T)
    b = load_bathymetry(_spec("topobathy"), (5000.0, 5000.0))
    assert b.n_fill == int((topo == -1).sum()) == 1897
    # every fill cell is land, and so is the ground; the deep sea is not
    lat_f, lon_f = (np.asarray(d["latitude"], float)[np.nonzero(topo == -1)[0]],
                    np.asarray(d["longitude"], float)[np.nonzero(topo == -1)[1]] - 360.0)
    x, y = b.from_latlon(lat_f, lon_f)
    inside = (x > 0) & (x < b.x_m[-1]) & (y > 0) & (y < b.y_m[-1])
    assert inside.sum() > 1000
    assert np.all(b.land_at(x[inside], y[inside]))
    deep = np.nonzero(topo < -200)
    x, y = b.from_latlon(np.asarray(d["latitude"], float)[deep[0]], np.asarray(d["longitude"], float)[deep[1]] - 360.0)
    ok = (x > 0) & (x < b.x_m[-1]) & (y > 0) & (y < b.y_m[-1])
    assert ok.sum() > 300 and not np.any(b.land_at(x[ok], y[ok]))


# -------------------------------------------------------------------- rasterization
def _sloped_world(tmp_path, res=(50.0, 40.0, 5.0), **kw):
    cell = 37.0
    x = np.arange(60) * cell
    y = np.arange(50) * cell
    X, Y = np.meshgrid(x, y)  # rows = y
    rows = -160.0 + 0.05 * X + 25.0 * np.sin(X / 150.0) * np.cos(Y / 210.0)
    rows += 200.0 * np.exp(-((X - 1500) ** 2 + (Y - 900) ** 2) / (2 * 120.0**2))  # an island
    np.savez(tmp_path / "slope.npz", elevation=rows, x_m=x, y_m=y)
    spec = WorldSpec(resolution=res, terrain=TerrainSpec(source=str(tmp_path / "slope.npz"), **kw))
    terrain, grid = terrain_grid(spec)
    return terrain, grid, RegularGridInterpolator((x, y), rows.T)


def test_free_voxels_keep_the_altitude_everywhere(tmp_path):
    alt, clear = 7.0, 1.5
    terrain, g, raw = _sloped_world(tmp_path, min_altitude_m=alt, min_depth_m=10.0, max_depth_m=150.0)
    out = np.zeros(g.shape, np.uint8)
    terrain.rasterize(g, out, clear, raw=False)
    free = out == 0
    assert 0.1 < free.mean() < 0.9
    ii, jj, kk = np.nonzero(free)
    dx, dy, dz = g.resolution
    zb = g.origin[2] + kk * dz
    worst = np.inf
    for a in np.linspace(0, 1, 7):  # corners (a, b in {0, 1}) and a dense sampling of the footprint
        for b in np.linspace(0, 1, 7):
            s = raw(np.c_[(ii + a) * dx, (jj + b) * dy])
            worst = min(worst, float((zb - s).min()))
    assert worst >= alt + clear - 1e-9
    assert np.all(zb + dz <= -10.0 + 1e-9) and np.all(zb >= -150.0 - 1e-9)
    # not over-conservative: each water column's lowest free voxel is within one voxel of the bound
    cols = free.any(axis=2)
    kmin = np.argmax(free, axis=2)[cols]
    ci, cj = np.nonzero(cols)
    dense = np.max([raw(np.c_[(ci + a) * dx, (cj + b) * dy]) for a in np.linspace(0, 1, 9) for b in np.linspace(0, 1, 9)],
                   axis=0)
    zlow = g.origin[2] + kmin * dz
    bound = np.maximum(dense + alt + clear, -150.0)
    assert np.all(zlow - bound < dz + 0.5)
    # the island's columns are blocked from top to bottom
    i_isl, j_isl = int(1500 // dx), int(900 // dy)
    assert out[i_isl, j_isl].all()


def test_raw_occupancy_is_the_seabed_itself(tmp_path):
    terrain, g, raw = _sloped_world(tmp_path, min_altitude_m=5.0)
    out = np.zeros(g.shape, np.uint8)
    terrain.rasterize(g, out, 0.0)  # build_world's raw call
    xc, yc, zc = (g.axis_centres(a) for a in range(3))
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    s = raw(np.c_[X.ravel(), Y.ravel()]).reshape(X.shape)
    expect = (zc[None, None, :] < s[:, :, None]) | (s >= 0)[:, :, None]
    mismatch = (out.astype(bool) != expect)
    # only columns next to the island may differ (nearest-node land rule)
    assert mismatch.sum() <= 0.002 * out.size
    below = zc[None, None, :] < s[:, :, None]
    assert out[below].all()


def test_signed_distance_planar_and_broadcast(tmp_path):
    x = np.arange(41) * 50.0
    y = np.arange(31) * 50.0
    X, Y = np.meshgrid(x, y)
    rows = -300.0 + 0.2 * X + 0.1 * Y
    np.savez(tmp_path / "plane.npz", elevation=rows, x_m=x, y_m=y)
    terrain, g = terrain_grid(WorldSpec(resolution=(100, 100, 10), terrain=TerrainSpec(source=str(tmp_path / "plane.npz"))))
    xs = g.axis_centres(0)[:, None, None]
    ys = g.axis_centres(1)[None, :, None]
    zs = g.axis_centres(2)[None, None, :]
    d = terrain.signed_distance(xs, ys, zs)
    assert d.shape == g.shape
    exact = (zs - (-300.0 + 0.2 * xs + 0.1 * ys)) / np.sqrt(1 + 0.2**2 + 0.1**2)
    np.testing.assert_allclose(d, exact, atol=1e-9)
    P = np.array([[500.0, 500.0, -100.0], [1000.0, 700.0, -300.0]])
    np.testing.assert_allclose(terrain.clearance(P), (P[:, 2] - (-300 + 0.2 * P[:, 0] + 0.1 * P[:, 1])) / np.sqrt(1.05))
    lo, hi = terrain.aabb()
    assert np.all(lo <= g.origin) and hi[2] <= g.upper_m[2] + 1e-9
    assert terrain.kind == "terrain"


# ----------------------------------------------------------------------- juan-de-fuca
@pytest.fixture(scope="module")
def jdf():
    sc = load_scenario("juan-de-fuca")
    w = build_world(sc.world, 0.5, 1.0, conservative=True, base_dir=None)
    return sc, w


def _raw_topobathy_oracle():
    from matplotlib import cbook

    d = cbook.get_sample_data("topobathy.npz")
    lat = np.asarray(d["latitude"], float)
    lon = np.asarray(d["longitude"], float) - 360.0
    return RegularGridInterpolator((lat, lon), np.asarray(d["topo"], float)), lat, lon, np.asarray(d["topo"], float)


def test_juan_de_fuca_plans_above_the_real_seabed(jdf):
    from pyproj import Transformer

    from ftastar.planners.astar import AStarPlanner
    from ftastar.planners.base import PlanningProblem

    sc, w = jdf
    t = w.terrain
    assert w.grid.n_voxels < 20_000_000 and tuple(w.grid.resolution) == (500.0, 500.0, 5.0)
    s, g = t.resolve_endpoints(sc)
    res = AStarPlanner().plan(PlanningProblem(w, s, g))
    assert res.found
    # the documented frame, rebuilt independently: AEQD at the region centre, origin at the SW corner
    lon0, lon1, lat0, lat1 = sc.world.terrain.region
    crs = f"+proj=aeqd +lat_0={0.5 * (lat0 + lat1)} +lon_0={0.5 * (lon0 + lon1)} +datum=WGS84 +units=m +no_defs"
    fwd = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    inv = Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
    n = np.linspace(0, 1, 300)
    west = fwd.transform(np.full_like(n, lon0), lat0 + n * (lat1 - lat0))[0].max()
    south = fwd.transform(lon0 + n * (lon1 - lon0), np.full_like(n, lat0))[1].max()
    np.testing.assert_allclose(t.bathy.offset_m, [west, south], atol=1e-3)
    # the start in the local frame is where its lat/lon projects to
    sx, sy = fwd.transform(sc.start_latlon[1], sc.start_latlon[0])
    np.testing.assert_allclose(s, [sx - west, sy - south, -sc.start_latlon[2]], atol=1e-6)
    # resample the waypoints every 0.5 * min(resolution)
    P = res.waypoints
    step = 0.5 * float(min(w.grid.resolution))
    pts = [P[:1]]
    for a, b in itertools.pairwise(P):
        k = max(int(np.ceil(np.linalg.norm(b - a) / step)), 1)
        pts.append(a + (b - a) * (np.arange(1, k + 1) / k)[:, None])
    S = np.vstack(pts)
    oracle, lat, lon, topo = _raw_topobathy_oracle()
    lo, la = inv.transform(S[:, 0] + west, S[:, 1] + south)
    seabed = oracle(np.c_[la, lo])
    altitude = S[:, 2] - seabed
    tspec = sc.world.terrain
    assert altitude.min() >= tspec.min_altitude_m
    depth = -S[:, 2]
    assert depth.min() >= tspec.min_depth_m - 1e-9 and depth.max() <= tspec.max_depth_m + 1e-9
    # never over a land or coast-fill data cell (nearest node)
    i = np.abs(lat[None, :] - la[:, None]).argmin(1)
    j = np.abs(lon[None, :] - lo[:, None]).argmin(1)
    assert np.all(topo[i, j] < -1)
    rep = t.path_report(S)
    assert abs(rep["min_altitude_m"] - altitude.min()) < 1e-6
    assert rep["max_depth_m"] == pytest.approx(depth.max()) and rep["min_depth_m"] == pytest.approx(depth.min())
    np.testing.assert_allclose(rep["samples_latlon"][0], sc.start_latlon, atol=1e-6)
    np.testing.assert_allclose(rep["samples_latlon"][-1], sc.goal_latlon, atol=1e-6)


# -------------------------------------------------------------------------- bad input
def _with(sc, **kw):
    data = sc.model_dump(mode="json", exclude_none=True)
    data.update(kw)
    return scenario_from_dict(data)


def test_endpoints_on_land_or_under_the_seabed(jdf):
    sc, w = jdf
    t = w.terrain
    with pytest.raises(InputError, match="under the seabed") as e:
        t.resolve_endpoints(_with(sc, start_latlon=[48.45, -124.62, 280.0]))
    assert e.value.field == "start_latlon" and "deep there" in e.value.problem
    with pytest.raises(InputError, match="on land") as e:  # Vancouver Island, inland
        t.resolve_endpoints(_with(sc, goal_latlon=[48.6, -124.0, 20.0]))
    assert e.value.field == "goal_latlon"
    with pytest.raises(InputError, match="min_altitude_m"):
        t.resolve_endpoints(_with(sc, start_latlon=[48.45, -124.62, 230.0]))
    with pytest.raises(InputError, match="outside the terrain"):
        t.resolve_endpoints(_with(sc, start_latlon=[47.0, -124.62, 50.0]))


def test_region_outside_coverage():
    with pytest.raises(InputError, match="coverage") as e:
        load_bathymetry(_spec("topobathy", region=(-130.0, -129.0, 48.2, 48.4)), (500.0, 500.0))
    assert e.value.field == "world.terrain.region"
    assert "-130" in e.value.problem and "lon -125.98" in e.value.problem


def test_netcdf_without_elevation_variable(tmp_path):
    _write_nc(tmp_path / "t.nc", var="temperature")
    with pytest.raises(InputError, match="no elevation variable") as e:
        read_source(_spec(tmp_path / "t.nc"))
    assert "temperature" in e.value.problem
    src = read_source(_spec(tmp_path / "t.nc", variable="temperature"))  # named explicitly it loads
    assert src.values.shape == (len(LON), len(LAT))


def test_mismatched_or_unordered_coordinates(tmp_path):
    np.savez(tmp_path / "bad.npz", elevation=np.zeros((5, 6)) - 10, lat=np.linspace(48, 49, 4), lon=np.linspace(-124, -123, 6))
    with pytest.raises(InputError, match="do not match the elevation grid"):
        read_source(_spec(tmp_path / "bad.npz"))
    np.savez(tmp_path / "bad2.npz", elevation=np.zeros((5, 6)) - 10, lat=np.linspace(48, 49, 5),
             lon=np.array([-124, -123.8, -123.9, -123.5, -123.3, -123.0]))
    with pytest.raises(InputError, match="not strictly monotonic"):
        read_source(_spec(tmp_path / "bad2.npz"))
    with pytest.raises(InputError, match="lon_min < lon_max") as e:
        scenario_from_dict({"name": "x", "world": {"terrain": {"source": "topobathy", "region": [-123, -124, 48, 48.5]}},
                            "start": [0, 0, 0], "goal": [1, 1, 1]})
    assert e.value.field == "world.terrain.region"


def test_juan_de_fuca_improved_ft_astar_keeps_altitude_on_every_sample():
    """The issue's acceptance: `plan juan-de-fuca --planner improved-ft-astar`, every final sample
    at least min_altitude above the seabed interpolated from the raw data, within the depth bounds."""
    from pyproj import Transformer

    from ftastar.pipeline import prepare, result_json, run

    setup = prepare("juan-de-fuca")
    res, m = run(setup, "improved-ft-astar")
    assert res.found, res.message
    sc, w = setup.scenario, setup.world
    lon0, lon1, lat0, lat1 = sc.world.terrain.region
    crs = f"+proj=aeqd +lat_0={0.5 * (lat0 + lat1)} +lon_0={0.5 * (lon0 + lon1)} +datum=WGS84 +units=m +no_defs"
    inv = Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
    west, south = w.terrain.bathy.offset_m
    S = res.samples
    oracle, *_ = _raw_topobathy_oracle()
    lo, la = inv.transform(S[:, 0] + west, S[:, 1] + south)
    altitude = S[:, 2] - oracle(np.c_[la, lo])
    tspec = sc.world.terrain
    assert altitude.min() >= tspec.min_altitude_m
    assert (-S[:, 2]).min() >= tspec.min_depth_m - 1e-9 and (-S[:, 2]).max() <= tspec.max_depth_m + 1e-9
    o = result_json(setup, res, m, with_samples=False)
    assert o["min_altitude_m"] == pytest.approx(w.terrain.path_report(S)["min_altitude_m"])
    assert o["min_altitude_m"] >= tspec.min_altitude_m
    assert "samples_latlon" not in o and "samples" not in o  # per-sample arrays come together (docs/frames.md)


def test_compiled_bilinear_equals_the_numpy_expression():
    """The compiled metric-grid bilinear (footprint maxima, the terrain's distance) equals numpy's, bit for bit."""
    from ftastar.world.terrain.projection import bilinear_metric

    rng = np.random.default_rng(0)
    E = rng.normal(size=(61, 47)) * 10 - 50
    dx, dy = 2.0, 2.5
    xmax, ymax = 60 * dx, 46 * dy
    # random points, points outside (clamped) and every node exactly
    x = np.concatenate([rng.uniform(-10, xmax + 10, 20000), np.repeat(np.arange(61) * dx, 47)])
    y = np.concatenate([rng.uniform(-10, ymax + 10, 20000), np.tile(np.arange(47) * dy, 61)])
    fx = np.clip(x, 0.0, xmax) / dx
    fy = np.clip(y, 0.0, ymax) / dy
    i = np.clip(np.floor(fx).astype(np.int64), 0, 59)
    j = np.clip(np.floor(fy).astype(np.int64), 0, 45)
    t, s = fx - i, fy - j
    f00, f10, f01, f11 = E[i, j], E[i + 1, j], E[i, j + 1], E[i + 1, j + 1]
    ref = ((1 - t) * (1 - s) * f00 + t * (1 - s) * f10 + (1 - t) * s * f01 + t * s * f11,
           ((1 - s) * (f10 - f00) + s * (f11 - f01)) / dx, ((1 - t) * (f01 - f00) + t * (f11 - f10)) / dy)
    got = bilinear_metric(E, dx, dy, xmax, ymax, x, y)
    for r, g in zip(ref, got):
        assert np.array_equal(r, g)
    assert np.array_equal(got[0][20000:], E.reshape(-1))  # at the nodes: the node values
