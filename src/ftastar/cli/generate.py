"""``ftastar generate``: write a seeded random scenario of controllable difficulty, or a synthetic seabed."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from ..errors import EXIT_NO_PATH, EXIT_OK, InputError
from ..outputs import write_text
from .common import add_quiet, add_seed, chatty, check_file_option, float_value, int_value

NAME = "generate"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the ``generate`` command."""
    s = sub.add_parser(NAME, help="write a seeded random scenario of controllable difficulty",
                       description="Draw a random scenario (seeded) and check it is feasible.")
    nonneg = float_value(minimum=0.0)
    positive = float_value(positive=True)
    s.add_argument("--obstacles", type=int_value(minimum=0), metavar="N", help="number of obstacles (default 8)")
    s.add_argument("--size", type=positive, nargs=3, metavar=("X", "Y", "Z"), help="world size, m (default 120 120 60)")
    s.add_argument("--resolution", type=positive, metavar="M", help="voxel size, m (default 1)")
    add_seed(s, "seed of the random draw (default 0)")
    s.add_argument("--size-range", type=positive, nargs=2, metavar=("LO", "HI"),
                   help="obstacle half-extent range, m (default 4 14)")
    s.add_argument("--shapes", help="shape weights, e.g. sphere=2,box=1,cylinder=0,ellipsoid=1")
    s.add_argument("--density", type=nonneg, metavar="F",
                   help="target obstacle volume fraction (overrides --obstacles)")
    s.add_argument("--clutter", type=nonneg, metavar="F", help="fraction of obstacles placed near start and goal (0..1)")
    s.add_argument("--clutter-radius", type=nonneg, metavar="M", help="metres (default 20)")
    s.add_argument("--max-tries", type=int_value(minimum=1), metavar="N",
                   help="draws until a feasible world (default 10); then flagged infeasible")
    s.add_argument("--check", choices=["astar", "endpoints", "none"], help="feasibility check (default astar)")
    s.add_argument("--current", metavar="TYPE", type=_current_type,
                   help="the world's current: none (default), uniform, shear, double-gyre or jet (scaled to the world)")
    s.add_argument("--current-ratio", type=nonneg, metavar="R",
                   help="the current's peak speed / the vehicle's cruise speed (>= 0; needs --current)")
    s.add_argument("--boundary-field", action="store_true", default=None,
                   help="write world.boundary_field: true (the faces repel in the safety field; docs/replanning.md)")
    s.add_argument("--name", help="scenario name (default gen-<params hash>-s<seed>)")
    s.add_argument("--params", metavar="FILE", help="YAML file of generator parameters (flags override it)")
    s.add_argument("--out", metavar="FILE",
                   help="scenario YAML to write (default: stdout); with --terrain the .nc file to write (required)")
    add_map_error_options(s)
    add_terrain_options(s, positive, nonneg)
    add_quiet(s)
    s.set_defaults(func=run)
    return s


#: options of the obstacle generator, refused with --terrain (dest, option)
_OBSTACLE_OPTIONS = (("obstacles", "--obstacles"), ("size", "--size"), ("resolution", "--resolution"),
                     ("size_range", "--size-range"), ("shapes", "--shapes"), ("density", "--density"),
                     ("clutter", "--clutter"), ("clutter_radius", "--clutter-radius"), ("max_tries", "--max-tries"),
                     ("check", "--check"), ("params", "--params"), ("current", "--current"),
                     ("current_ratio", "--current-ratio"), ("map_error", "--map-error"),
                     ("map_error_seed", "--map-error-seed"), ("map_error_report", "--map-error-report"),
                     ("map_error_from", "--map-error-from"), ("boundary_field", "--boundary-field"))
#: options that only mean something with --terrain (dest, option)
_TERRAIN_OPTIONS = (("cells", "--cells"), ("cell_size", "--cell-size"), ("depth", "--depth"), ("relief", "--relief"),
                    ("hurst", "--hurst"), ("ridges", "--ridges"), ("pinnacles", "--pinnacles"),
                    ("pinnacle_height", "--pinnacle-height"), ("scenario", "--scenario"),
                    ("min_altitude", "--min-altitude"), ("dz", "--dz"))


def add_map_error_options(s: argparse.ArgumentParser) -> None:
    """The ``--map-error`` option group: write a wrong prior map as ``world:`` and the real world as ``truth:``."""
    m = s.add_argument_group("map errors (--map-error; docs/replanning-maps.md)")
    m.add_argument("--map-error", metavar="KEY=VALUE,...",
                   help="make the written world: a wrong prior map and add truth: (the drawn world), e.g. "
                        "drop_fraction=0.3,shift_fraction=0.1,shift_m=10; keys: drop_fraction or drop_count, "
                        "shift_fraction + shift_m (m) [+ shift_vertical=true], scale_fraction [+ scale_range=0.7:1.3], "
                        "unseen_count [+ unseen_near_route_m, unseen_size_range=2:6], check (astar|endpoints), "
                        "max_tries")
    m.add_argument("--map-error-seed", type=int_value(minimum=0), metavar="N",
                   help="seed of the map error's draw (default: --seed)")
    m.add_argument("--map-error-report", metavar="FILE",
                   help="also write the map-error report (what was dropped, shifted, scaled, added) as JSON")
    m.add_argument("--map-error-from", metavar="SCENARIO",
                   help="apply --map-error to this scenario (its world: is the truth) instead of drawing a world; "
                        "needed for seabed errors (seabed_bias_m, seabed_noise_m: the true seabed is written beside "
                        "--out as <name>-truth-seabed.npz)")


def parse_map_error(text: str) -> dict[str, Any]:
    """``--map-error`` as ``{key: value}`` (values as text, ``lo:hi`` as a pair; the schema converts them)."""
    out: dict[str, Any] = {}
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        key, eq, value = part.partition("=")
        key, value = key.strip(), value.strip()
        if not eq or not key or not value:
            raise InputError("--map-error", f"expected key=value[,key=value...], got {text!r}")
        if key in out:
            raise InputError("--map-error", f"{key} given twice")
        out[key] = value.split(":") if ":" in value else value
    if not out:
        raise InputError("--map-error", "give at least one key=value, e.g. drop_fraction=0.3")
    return out


def add_terrain_options(s: argparse.ArgumentParser, positive, nonneg) -> None:
    """The ``--terrain`` option group: a seeded synthetic seabed written as CF netCDF."""
    from ..experiments.seabed import SeabedParams

    d = SeabedParams()
    t = s.add_argument_group("synthetic seabed (--terrain)")
    t.add_argument("--terrain", action="store_true",
                   help="write a seeded synthetic seabed (fractal relief, ridges, pinnacles) as CF-1.8 netCDF "
                        "to --out instead of an obstacle scenario")
    t.add_argument("--cells", type=int_value(minimum=16), nargs=2, metavar=("NX", "NY"),
                   help=f"samples along x (east) and y (north) (default {d.nx} {d.ny})")
    t.add_argument("--cell-size", type=positive, metavar="M", help=f"sample spacing, m (default {d.cell_size_m:g})")
    t.add_argument("--depth", type=positive, metavar="M", help=f"mean seabed depth, m (default {d.depth_m:g})")
    t.add_argument("--relief", type=nonneg, metavar="M",
                   help=f"standard deviation of the fractal relief, m (default {d.relief_m:g})")
    t.add_argument("--hurst", type=float_value(minimum=0.0, maximum=1.0), metavar="H",
                   help=f"Hurst exponent in (0, 1): 0.3 rough .. 0.9 smooth (default {d.hurst:g})")
    t.add_argument("--ridges", type=int_value(minimum=0), metavar="N", help=f"number of linear ridges (default {d.ridges})")
    t.add_argument("--pinnacles", type=int_value(minimum=0), metavar="N",
                   help=f"number of steep Gaussian pinnacles (default {d.pinnacles})")
    t.add_argument("--pinnacle-height", type=positive, metavar="M",
                   help="typical pinnacle height above the surrounding seabed, m (default 4 x relief, at least 5)")
    t.add_argument("--scenario", metavar="FILE",
                   help="also write a scenario YAML planning corner to corner over the seabed")
    t.add_argument("--min-altitude", type=nonneg, metavar="M",
                   help="the scenario's world.terrain.min_altitude_m (default 5)")
    t.add_argument("--dz", type=positive, metavar="M", help="the scenario's vertical voxel size, m (default 1)")


def _current_type(text: str) -> str:
    """``--current``: one of the generator's current types."""
    from ..experiments.generator import CURRENTS

    if text not in CURRENTS:
        raise argparse.ArgumentTypeError(f"must be one of {', '.join(CURRENTS)}, got {text!r}")
    return text


def parse_shapes(text: str | None) -> dict[str, float] | None:
    """``--shapes`` as ``{shape: weight}`` (a bare name weighs 1); None when not given."""
    if text is None:
        return None
    out = {}
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        name, _, w = part.partition("=")
        try:
            out[name.strip()] = float(w) if w else 1.0
        except ValueError:
            raise InputError("--shapes", f"expected name=weight[,name=weight...], got {text!r}") from None
    return out


def run(args: argparse.Namespace) -> int:
    """Generate and write; exit 0, or 3 when the scenario was flagged infeasible."""
    from ..experiments.generator import generate, params_from_dict, scenario_yaml
    from ..yaml_io import load_yaml_file

    if args.terrain:
        return run_terrain(args)
    given = [opt for dest, opt in _TERRAIN_OPTIONS if getattr(args, dest) is not None]
    if given:
        raise InputError(given[0], "only applies with --terrain")
    check_file_option(args.out, "--out")
    check_file_option(args.map_error_report, "--map-error-report", (".json",))
    if args.map_error_from is not None:
        return run_map_error_from(args)
    d: dict[str, Any] = {}
    if args.params:
        loaded = load_yaml_file(args.params, "--params")
        if loaded is None:
            loaded = {}
        if not isinstance(loaded, dict):
            raise InputError("--params", "must be a YAML mapping of generator parameters")
        d = loaded
    over = {"obstacles": args.obstacles, "size": tuple(args.size) if args.size else None,
            "resolution": args.resolution, "size_range": tuple(args.size_range) if args.size_range else None,
            "shapes": parse_shapes(args.shapes), "density": args.density, "clutter": args.clutter,
            "clutter_radius_m": args.clutter_radius, "max_tries": args.max_tries, "check": args.check,
            "name": args.name, "boundary_field": args.boundary_field}
    d.update({k: v for k, v in over.items() if v is not None})
    if args.current is not None:
        d["current"] = args.current
        if args.current == "none":
            d.pop("current_ratio", None)
    if args.current_ratio is not None:
        if d.get("current", "none") == "none":
            raise InputError("--current-ratio", "needs a current type: --current uniform, shear, double-gyre or jet")
        d["current_ratio"] = args.current_ratio
    elif d.get("current", "none") != "none" and d.get("current_ratio") is None:
        raise InputError("--current-ratio", f"--current {d['current']} needs the current's peak speed as a fraction "
                                            "of the vehicle's cruise speed, e.g. --current-ratio 0.5")
    if args.map_error is not None:
        from ..experiments.map_error import map_error_spec_from_dict

        me: dict[str, Any] = dict(d.get("map_error") or {})
        me.update(parse_map_error(args.map_error))
        d["map_error"] = map_error_spec_from_dict(me, "--map-error").model_dump()
    for opt, val in (("--map-error-seed", args.map_error_seed), ("--map-error-report", args.map_error_report)):
        if val is not None and d.get("map_error") is None:
            raise InputError(opt, "needs --map-error (or map_error in --params)")
    if args.map_error_seed is not None:
        d["map_error_seed"] = args.map_error_seed
    g = generate(params_from_dict(d, "generate"), args.seed, strict_map_error=True)
    text = scenario_yaml(g.scenario)
    m = g.meta
    verdict = {True: "feasible", False: "INFEASIBLE (flagged feasible: false)", None: "not checked"}[m["feasible"]]
    note = (f"{g.scenario.name}: {m['n_obstacles']} obstacles, seed {m['seed']}, attempt {m['attempt']}, {verdict}"
            + (f", A* path {m['astar_length_m']:.1f} m" if m.get("astar_length_m") is not None else ""))
    rep = m.get("map_error")
    if rep is not None:
        note += (f"; prior map: {rep['n_dropped']} dropped, {rep['n_shifted']} shifted, {rep['n_scaled']} scaled, "
                 f"{rep['n_unseen']} unseen")
    if args.map_error_report and rep is not None:
        import json

        from ..world.truth import map_errors

        body = {"scenario": g.scenario.name, "report": rep, "map_errors": map_errors(g.scenario)}
        write_text(args.map_error_report, json.dumps(body, indent=1, sort_keys=True) + "\n", "--map-error-report")
    if args.out:
        out = write_text(args.out, text, "--out")
        if chatty(args):
            print(f"wrote {out}: {note}")
    else:
        sys.stdout.write(text)
        if chatty(args):
            print(note, file=sys.stderr)
    return EXIT_NO_PATH if m["feasible"] is False else EXIT_OK


#: options that draw a world, refused with --map-error-from (dest, option)
_DRAW_OPTIONS = (*(o for o in _OBSTACLE_OPTIONS if not o[0].startswith("map_error")), ("name", "--name"))


def _rebased(path: str, src_dir: str, out_dir: str) -> str:
    """A data path relative to the input scenario, made relative to the output's directory."""
    if path == "topobathy" or os.path.isabs(path):
        return path
    return os.path.relpath(os.path.abspath(os.path.join(src_dir, path)), out_dir)


def run_map_error_from(args: argparse.Namespace) -> int:
    """``generate --map-error-from SCENARIO``: the scenario's world is the truth; write it with a wrong prior."""
    import json
    from pathlib import Path

    from ..experiments.generator import scenario_yaml
    from ..experiments.map_error import apply_map_error, map_error_spec_from_dict
    from ..world.scenario import scenario_from_dict
    from ..world.truth import map_errors
    from ..yaml_io import load_yaml_file

    given = [opt for dest, opt in _DRAW_OPTIONS if getattr(args, dest) is not None]
    if given:
        raise InputError(given[0], "does not apply with --map-error-from (the scenario's world is the truth)")
    if args.map_error is None:
        raise InputError("--map-error-from", "needs --map-error (what to get wrong), e.g. --map-error seabed_bias_m=2")
    spec = map_error_spec_from_dict(parse_map_error(args.map_error), "--map-error")
    data = load_yaml_file(args.map_error_from, "--map-error-from")
    src = scenario_from_dict(data, args.map_error_from)  # a bad scenario names its field
    assert isinstance(data, dict)  # scenario_from_dict refuses anything else
    src_dir = os.path.dirname(os.path.abspath(args.map_error_from))
    out_dir = os.path.dirname(os.path.abspath(args.out)) if args.out else os.getcwd()
    d = json.loads(json.dumps(data))
    w = d["world"]
    for key in ("voxel_map",):
        if w.get(key):
            w[key] = _rebased(w[key], src_dir, out_dir)
    if isinstance(w.get("terrain"), dict) and w["terrain"].get("source"):
        w["terrain"]["source"] = _rebased(w["terrain"]["source"], src_dir, out_dir)
    terrain_out = None
    if spec.seabed_bias_m or spec.seabed_noise_m:
        if not args.out:
            raise InputError("--out", "seabed errors write the true seabed beside the scenario: give --out FILE.yaml")
        terrain_out = f"{Path(args.out).stem}-truth-seabed.npz"
        check_file_option(os.path.join(out_dir, terrain_out), "--out")
    seed = args.seed if args.map_error_seed is None else args.map_error_seed
    out_d, report = apply_map_error(d, spec, seed, terrain_out, base_dir=out_dir)
    sc = scenario_from_dict(out_d, os.path.join(out_dir, "scenario.yaml"))
    head = (f"# {src.name} with a wrong prior map (ftastar generate --map-error-from, seed {seed}): world: is the\n"
            f"# prior, truth: the real world; {report.summary()}\n")
    text = head + scenario_yaml(sc)
    note = report.summary() + (f"; true seabed {terrain_out}" if terrain_out else "")
    if args.map_error_report:
        body = {"scenario": sc.name, "report": report.as_dict(), "map_errors": map_errors(sc)}
        write_text(args.map_error_report, json.dumps(body, indent=1, sort_keys=True) + "\n", "--map-error-report")
    if args.out:
        out = write_text(args.out, text, "--out")
        if chatty(args):
            print(f"wrote {out}: {note}")
    else:
        sys.stdout.write(text)
        if chatty(args):
            print(note, file=sys.stderr)
    return EXIT_OK


def run_terrain(args: argparse.Namespace) -> int:
    """``generate --terrain``: write the seabed netCDF (and optionally a scenario YAML); exit 0."""
    from ..experiments.seabed import SeabedParams, generate_seabed, seabed_scenario, write_seabed

    given = [opt for dest, opt in _OBSTACLE_OPTIONS if getattr(args, dest) is not None]
    if given:
        raise InputError(given[0], "does not apply with --terrain (see the 'synthetic seabed' options)")
    if not args.out:
        raise InputError("--out", "--terrain needs the netCDF file to write (e.g. --out seabed.nc)")
    check_file_option(args.out, "--out", (".nc",))
    if args.scenario:
        check_file_option(args.scenario, "--scenario", (".yaml", ".yml"))
    if args.hurst is not None and not 0.0 < args.hurst < 1.0:
        raise InputError("--hurst", f"must be in (0, 1) (exclusive), got {args.hurst:g}")
    d = SeabedParams()
    nx, ny = args.cells if args.cells else (d.nx, d.ny)
    over = {"cell_size_m": args.cell_size, "depth_m": args.depth, "relief_m": args.relief, "hurst": args.hurst,
            "ridges": args.ridges, "pinnacles": args.pinnacles, "pinnacle_height_m": args.pinnacle_height}
    params = SeabedParams(nx=nx, ny=ny, seed=args.seed, **{k: v for k, v in over.items() if v is not None})
    params.validate()
    cmd = "ftastar generate --terrain " + " ".join(
        f"{opt} {' '.join(str(v) for v in val) if isinstance(val, (list, tuple)) else val}"
        for dest, opt in (("cells", "--cells"), ("cell_size", "--cell-size"), ("depth", "--depth"),
                          ("relief", "--relief"), ("hurst", "--hurst"), ("ridges", "--ridges"),
                          ("pinnacles", "--pinnacles"), ("pinnacle_height", "--pinnacle-height"))
        if (val := getattr(args, dest)) is not None) + f" --seed {args.seed}"
    seabed = generate_seabed(params)
    out = write_seabed(seabed, args.out, "--out", history=cmd)
    e = seabed.elevation_m
    note = (f"{nx} x {ny} cells at {params.cell_size_m:g} m, seed {params.seed}: elevation {float(e.min()):.1f}.."
            f"{float(e.max()):.1f} m (mean {float(e.mean(dtype=float)):.1f}), {params.ridges} ridges, "
            f"{params.pinnacles} pinnacles")
    if chatty(args):
        print(f"wrote {out}: {note}")
    if args.scenario:
        import yaml

        scen_dir = os.path.dirname(os.path.abspath(args.scenario))
        source = os.path.relpath(os.path.abspath(args.out), scen_dir)
        alt = 5.0 if args.min_altitude is None else args.min_altitude
        dz = 1.0 if args.dz is None else args.dz
        sc = seabed_scenario(seabed, source, min_altitude_m=alt, dz_m=dz, name=args.name)
        text = (f"# Generated by {cmd}\n# terrain.source is relative to this file\n"
                + yaml.safe_dump(sc, sort_keys=False, default_flow_style=None))
        sp = write_text(args.scenario, text, "--scenario")
        if chatty(args):
            print(f"wrote {sp}: {sc['name']}, start {sc['start']} -> goal {sc['goal']}")
    return EXIT_OK
