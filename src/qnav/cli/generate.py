"""``qnav generate``: write a generated map (rooms, maze, corridors, hall, random) as a MovingAI ``.map``."""

from __future__ import annotations

import argparse

from qnav.cli.args import add_seed_option, check_force, file_name
from qnav.cli.notes import wrote
from qnav.errors import ArgumentError
from qnav.fileio.jsontext import json_text
from qnav.world.generators.registry import (
    MAP_KINDS,
    check_params,
    generate,
    map_kind,
    parse_kind_spec,
    parse_size,
)


def _epilog() -> str:
    lines = ["kinds and their parameters (--param NAME=VALUE):"]
    for kind in MAP_KINDS.values():
        lines.append(f"  {kind.name:10} {kind.description}")
        for name, param in kind.params.items():
            shown = "auto" if param.default is None else param.default
            lines.append(f"  {'':10}   {name}={shown}: {param.help}")
    return "\n".join(lines)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "generate",
        epilog=_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "kind",
        nargs="?",
        metavar="KIND",
        help=f"one of {', '.join(MAP_KINDS)}, or a spec KIND:WxH[:NAME=VALUE,...]",
    )
    p.add_argument("--size", metavar="WxH", help="map size in cells, e.g. 64x64 (or in the spec)")
    add_seed_option(p, "seed of the map (default 0)")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the kind (repeatable); see the list below",
    )
    p.add_argument("--out", type=file_name, metavar="FILE.map", help="output map (default: NAME.map)")
    p.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    p.add_argument("--list", action="store_true", help="list the kinds and their parameters, and stop")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def _request(args: argparse.Namespace) -> tuple[str, int, int, dict[str, object]]:
    """The kind, size and parameters asked for, from KIND (or a spec), --size and --param."""
    if args.kind is None:
        raise ArgumentError(f"generate: give a KIND ({', '.join(MAP_KINDS)}) or --list")
    if ":" in args.kind:
        if args.size is not None:
            raise ArgumentError(f"--size: the spec {args.kind!r} gives the size already")
        kind, width, height, params = parse_kind_spec(args.kind)
    else:
        if args.size is None:
            raise ArgumentError(f"generate {args.kind}: give --size WxH, e.g. --size 64x64")
        kind = map_kind(args.kind).name
        width, height = parse_size(args.size, "--size")
        params = {}
    raw: dict[str, str] = {}
    for item in args.param:
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not name:
            raise ArgumentError(f"--param: {item!r} must be NAME=VALUE")
        if name in raw or name in params:
            raise ArgumentError(f"--param: {name} is given twice")
        raw[name] = value
    params.update(check_params(MAP_KINDS[kind], raw, "--param"))
    return kind, width, height, params


def run(args: argparse.Namespace) -> int:
    from qnav.fileio.writing import claim_outputs
    from qnav.world.movingai import write_map

    if args.list:
        print(_epilog())
        return 0
    kind, width, height, params = _request(args)
    if args.out is not None:
        check_force(args.out, args.force, "--out", suffix=".map")
    grid = generate(kind, width, height, args.seed, **params)
    out = args.out or f"{grid.name}.map"
    check_force(out, args.force, "--out", suffix=".map")
    with claim_outputs([("--out", out)], args.force):
        path = write_map(grid, out, force=args.force)
    wrote(args, path)
    if args.json:
        info = {"name": grid.name, "kind": kind, "width": width, "height": height, "seed": args.seed}
        print(json_text({**info, "free": grid.free_count, "source": grid.source, "out": str(path)}))
        return 0
    print(f"{grid.name}: {grid.width}x{grid.height}, {grid.free_count} free cells -> {path}")
    return 0
