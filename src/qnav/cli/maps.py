"""``qnav maps``: list the built-in maps."""

from __future__ import annotations

import argparse

from qnav.fileio.jsontext import json_text
from qnav.world.builtin import BUILTINS, load_builtin


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("maps")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    rows = []
    for entry in BUILTINS.values():
        grid = load_builtin(entry.name)
        rows.append(
            {
                "name": f"builtin:{entry.name}",
                "kind": entry.kind,
                "width": grid.width,
                "height": grid.height,
                "free": grid.free_count,
                "scen": entry.scen is not None,
                "description": entry.description,
            }
        )
    if args.json:
        print(json_text(rows, indent=2))
        return 0
    print(f"{'name':32} {'kind':8} {'size':>9} {'free':>7} {'scen':4}  description")
    for r in rows:
        size = f"{r['width']}x{r['height']}"
        print(
            f"{r['name']:32} {r['kind']:8} {size:>9} {r['free']:>7} {'yes' if r['scen'] else '':4}  "
            f"{r['description']}"
        )
    return 0
