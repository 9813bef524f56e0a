"""``ftastar scenarios``: list the bundled scenarios."""

from __future__ import annotations

import argparse

from ..errors import EXIT_OK
from .common import add_quiet

NAME = "scenarios"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the ``scenarios`` command."""
    s = sub.add_parser(NAME, help="list the bundled scenarios", description="List the bundled scenarios.")
    add_quiet(s)
    s.set_defaults(func=run)
    return s


def run(args: argparse.Namespace) -> int:
    """Print each bundled scenario's name and description (names only with ``--quiet``)."""
    from ..world.scenario import bundled_names, load_scenario

    for name in bundled_names():
        if args.quiet:
            print(name)
            continue
        sc = load_scenario(name)
        print(f"{name:14s} {sc.description}")
    return EXIT_OK
