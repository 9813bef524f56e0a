"""``ftastar generate``: write a seeded random scenario of controllable difficulty."""

from __future__ import annotations

import argparse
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
    s.add_argument("--name", help="scenario name (default gen-<params hash>-s<seed>)")
    s.add_argument("--params", metavar="FILE", help="YAML file of generator parameters (flags override it)")
    s.add_argument("--out", metavar="FILE", help="scenario YAML to write (default: stdout)")
    add_quiet(s)
    s.set_defaults(func=run)
    return s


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

    check_file_option(args.out, "--out")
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
            "name": args.name}
    d.update({k: v for k, v in over.items() if v is not None})
    g = generate(params_from_dict(d, "generate"), args.seed)
    text = scenario_yaml(g.scenario)
    m = g.meta
    verdict = {True: "feasible", False: "INFEASIBLE (flagged feasible: false)", None: "not checked"}[m["feasible"]]
    note = (f"{g.scenario.name}: {m['n_obstacles']} obstacles, seed {m['seed']}, attempt {m['attempt']}, {verdict}"
            + (f", A* path {m['astar_length_m']:.1f} m" if m.get("astar_length_m") is not None else ""))
    if args.out:
        out = write_text(args.out, text, "--out")
        if chatty(args):
            print(f"wrote {out}: {note}")
    else:
        sys.stdout.write(text)
        if chatty(args):
            print(note, file=sys.stderr)
    return EXIT_NO_PATH if m["feasible"] is False else EXIT_OK
