"""Synthetic seabeds (``generate --terrain``): reproducibility, statistics, the CF file, the loader, bad input.

Oracles are independent of the generator: numpy statistics, scipy's Gaussian
filter for the pinnacles, scipy's bilinear interpolation of the raw file grid
for the altitude of every planned sample.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scipy.interpolate import RegularGridInterpolator
from scipy.ndimage import gaussian_filter

from contract import assert_contract, run_cli
from ftastar.errors import InputError
from ftastar.experiments.seabed import SeabedParams, generate_seabed, write_seabed
from ftastar.world.terrain import read_netcdf


def test_same_seed_same_array_other_seed_other_array():
    p = SeabedParams(nx=96, ny=80, cell_size_m=2.0, ridges=2, pinnacles=3, seed=11)
    a = generate_seabed(p).elevation_m
    b = generate_seabed(p).elevation_m
    c = generate_seabed(SeabedParams(nx=96, ny=80, cell_size_m=2.0, ridges=2, pinnacles=3, seed=12)).elevation_m
    assert a.shape == (80, 96) and a.dtype == np.float32
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1.0


def test_mean_depth_and_relief_std():
    p = SeabedParams(nx=256, ny=192, depth_m=120.0, relief_m=7.5, ridges=0, pinnacles=0, seed=3)
    e = generate_seabed(p).elevation_m.astype(np.float64)
    assert e.mean() == pytest.approx(-120.0, abs=1e-3)
    assert e.std() == pytest.approx(7.5, rel=1e-3)
    assert e.max() < 0.0  # all under water at this depth/relief
    # with ridges and pinnacles the mean depth is still exact
    e2 = generate_seabed(SeabedParams(nx=256, ny=192, depth_m=120.0, relief_m=7.5, ridges=3, pinnacles=6,
                                      seed=3)).elevation_m.astype(np.float64)
    assert e2.mean() == pytest.approx(-120.0, abs=1e-3) and e2.std() > 7.5


def test_hurst_exponent_sets_roughness():
    """A rougher surface (small H) has more energy at the shortest wavelengths: larger cell-to-cell slopes."""

    def slope_rms(h):
        e = generate_seabed(SeabedParams(nx=256, ny=256, relief_m=5.0, hurst=h, ridges=0, pinnacles=0,
                                         seed=5)).elevation_m.astype(np.float64)
        return np.sqrt(np.mean(np.diff(e, axis=1) ** 2))

    assert slope_rms(0.3) > 3.0 * slope_rms(0.9)


def test_pinnacles_stand_above_the_smoothed_surface():
    kw = dict(nx=256, ny=256, cell_size_m=2.0, relief_m=3.0, hurst=0.8, ridges=0, seed=8)
    with_p = generate_seabed(SeabedParams(pinnacles=4, pinnacle_height_m=30.0, **kw))
    without = generate_seabed(SeabedParams(pinnacles=0, **kw)).elevation_m.astype(np.float64)
    e = with_p.elevation_m.astype(np.float64)
    resid = e - gaussian_filter(e, sigma=20.0, mode="wrap")
    base = without - gaussian_filter(without, sigma=20.0, mode="wrap")
    assert resid.max() > 0.5 * 30.0 * 0.7  # the smallest pinnacle is 0.7 x the height
    assert base.max() < 0.3 * resid.max()
    # each pinnacle peak is where the generator says
    for pin in with_p.features["pinnacles"]:
        i, j = (int(round(c / 2.0)) for c in pin["centre_m"])
        win = resid[max(j - 3, 0):j + 4, max(i - 3, 0):i + 4]
        assert win.max() > 0.4 * pin["height_m"]


def test_ridges_are_present():
    kw = dict(nx=200, ny=200, relief_m=2.0, pinnacles=0, seed=4)
    flat = generate_seabed(SeabedParams(ridges=0, **kw)).elevation_m.astype(np.float64)
    ridged = generate_seabed(SeabedParams(ridges=2, **kw))
    diff = ridged.elevation_m.astype(np.float64) - flat
    diff -= np.median(diff)  # the mean shift
    assert diff.max() > 0.5 * 2.0 * 2.0 * 0.6  # ridge height ~ 2 x relief, at least 0.6 of it
    assert len(ridged.features["ridges"]) == 2


@pytest.mark.parametrize("kw, field", [
    ({"nx": 8}, "--cells"),
    ({"cell_size_m": 0.0}, "--cell-size"),
    ({"depth_m": -5.0}, "--depth"),
    ({"relief_m": float("nan")}, "--relief"),
    ({"hurst": 1.0}, "--hurst"),
    ({"ridges": -1}, "--ridges"),
    ({"pinnacle_height_m": 0.0}, "--pinnacle-height"),
])
def test_bad_parameters_name_the_option(kw, field):
    with pytest.raises(InputError) as e:
        generate_seabed(SeabedParams(**kw))
    assert e.value.field == field


def test_file_is_cf_and_read_by_the_loader(tmp_path):
    sb = generate_seabed(SeabedParams(nx=64, ny=48, cell_size_m=2.5, seed=2))
    path = write_seabed(sb, tmp_path / "s.nc")
    assert not [p for p in tmp_path.iterdir() if ".part" in p.name]
    with xr.open_dataset(path) as ds:
        assert ds.attrs["Conventions"] == "CF-1.8" and int(ds.attrs["seed"]) == 2
        assert ds["elevation"].dims == ("y", "x")
        assert ds["elevation"].attrs["units"] == "m" and ds["elevation"].attrs["positive"] == "up"
        assert ds["elevation"].attrs["standard_name"] == "height_above_mean_sea_level"
        for ax in ("x", "y"):
            assert ds[ax].attrs["units"] == "m" and ds[ax].attrs["axis"] == ax.upper()
            assert ds[ax].attrs["standard_name"] == f"projection_{ax}_coordinate"
        np.testing.assert_array_equal(ds["elevation"].values, sb.elevation_m)
        np.testing.assert_allclose(ds["x"].values, np.arange(64) * 2.5)
    src = read_netcdf(Path(path))
    assert not src.geographic  # metres, not mistaken for degrees (values < 360)
    np.testing.assert_array_equal(src.values, sb.elevation_m.T.astype(np.float64))


@pytest.mark.slow
def test_cli_seabed_scenario_plans_above_min_altitude(tmp_path):
    """`generate --terrain --scenario`, then plan it: every sample >= min altitude over the raw grid."""
    import ftastar

    nc, yml = tmp_path / "seabed.nc", tmp_path / "seabed.yaml"
    proc = run_cli(["generate", "--terrain", "--out", str(nc), "--cells", "200", "200", "--cell-size", "2",
                    "--relief", "4", "--pinnacles", "4", "--ridges", "2", "--seed", "7", "--scenario", str(yml),
                    "--min-altitude", "6", "--quiet"])
    assert proc.returncode == 0, proc.stderr.decode()
    assert proc.stdout == b"" and nc.is_file() and yml.is_file()
    p = ftastar.plan(str(yml), "astar")
    assert p.found, p.result.message
    w = p.world
    np.testing.assert_array_equal(w.terrain.bathy.offset_m, [0.0, 0.0])  # local frame = the file's metres
    with xr.open_dataset(nc) as ds:
        raw = RegularGridInterpolator((ds["y"].values, ds["x"].values), ds["elevation"].values.astype(np.float64))
    S = p.result.samples
    altitude = S[:, 2] - raw(np.c_[S[:, 1], S[:, 0]])
    assert altitude.min() >= 6.0
    # corner to corner: the path spans most of the 398 m diagonal extent
    assert np.hypot(*(S[-1, :2] - S[0, :2])) > 0.9 * np.hypot(398, 398)


@pytest.mark.parametrize("args, names", [
    (["--cells", "10", "10"], "--cells"),
    (["--cells", "200"], "--cells"),
    (["--cell-size", "0"], "--cell-size"),
    (["--depth", "-3"], "--depth"),
    (["--relief", "abc"], "--relief"),
    (["--hurst", "1"], "--hurst"),
    (["--hurst", "0"], "--hurst"),
    (["--ridges", "-1"], "--ridges"),
    (["--pinnacles", "2.5"], "--pinnacles"),
    (["--pinnacle-height", "inf"], "--pinnacle-height"),
    (["--obstacles", "4"], "--obstacles"),
    (["--scenario", "SCEN.txt"], "--scenario"),
    (["--min-altitude", "-1"], "--min-altitude"),
    (["--dz", "0"], "--dz"),
])
def test_bad_terrain_cli_input(tmp_path, args, names):
    args = [a.replace("SCEN", str(tmp_path / "s")) for a in args]
    proc = run_cli(["generate", "--terrain", "--out", str(tmp_path / "s.nc"), "--cells", "32", "32", *args])
    assert_contract(proc, code=2, names=names, out_dir=tmp_path)
    assert not (tmp_path / "s.nc").exists()


@pytest.mark.parametrize("args, names", [
    (["generate", "--terrain"], "--out"),
    (["generate", "--terrain", "--out", "OUT/s.yaml"], "--out"),
    (["generate", "--terrain", "--out", "OUT"], "--out"),  # a directory
    (["generate", "--ridges", "3"], "--ridges"),
    (["generate", "--scenario", "OUT/x.yaml"], "--scenario"),
])
def test_bad_terrain_cli_combinations(tmp_path, args, names):
    proc = run_cli([a.replace("OUT", str(tmp_path)) for a in args])
    assert_contract(proc, code=2, names=names, out_dir=tmp_path)
