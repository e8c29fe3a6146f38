"""``qnav bench rl``: qnav's learner against Stable-Baselines3 PPO, DQN and sb3-contrib
MaskablePPO on ``qnav/GridNav-v0``, judged on the same unseen maps (:mod:`qnav.bench.rl`)."""

from __future__ import annotations

import argparse
import sys

from qnav.errors import ArgumentError
from qnav.fileio.jsontext import json_text

#: ``--quick``: a run of a minute or two that exercises every agent (the CLI's test uses it).
QUICK = {"train_maps": 2, "eval_maps": 1, "pairs": 10, "size": "12x12", "steps": 2_000, "seeds": 1}


def define(parser: argparse.ArgumentParser) -> None:
    """The options of ``qnav bench rl``."""
    from qnav.bench.rl import AGENTS, ESCAPES, RLBenchConfig
    from qnav.bench.rl_agents import REGIMES

    d = RLBenchConfig()
    r = parser
    r.add_argument("--train-maps", type=int, help=f"random training fields (default {d.train_maps})")
    r.add_argument("--eval-maps", type=int, help=f"unseen fields to judge on (default {d.eval_maps})")
    r.add_argument("--pairs", type=int, help=f"start/goal pairs per unseen field (default {d.pairs})")
    r.add_argument("--size", metavar="WxH", help=f"field size (default {d.size[0]}x{d.size[1]})")
    r.add_argument("--density", type=float, default=d.density, help=f"obstacle density (default {d.density})")
    r.add_argument(
        "--steps",
        type=int,
        help="the environment-step budget of every agent, qnav's learner included (default 200,000; "
        "--regime general: the general preset's own step count)",
    )
    r.add_argument(
        "--seed", type=int, default=0, help="first seed of the training maps and agents (default 0)"
    )
    r.add_argument(
        "--seeds", type=int, help=f"seeds to run, from --seed on (default {len(d.seeds)}; intervals need 3)"
    )
    r.add_argument(
        "--escape",
        choices=ESCAPES,
        default=d.escape,
        help="the shared drive's loop breaker: on, off, or both, judged from one training (default both)",
    )
    r.add_argument(
        "--regime",
        choices=REGIMES,
        default=d.regime,
        help="random: train on --train-maps random fields; general: on the general preset's maps, "
        "qnav's learner running the preset (default random)",
    )
    r.add_argument(
        "--agents", nargs="+", choices=AGENTS, default=list(AGENTS), help="agents (default: all four)"
    )
    r.add_argument(
        "--quick",
        action="store_true",
        help="2 training fields of 12x12, 1 unseen field x 10 pairs, 2,000 steps, 1 seed: a smoke run "
        "(the other options still override it)",
    )
    r.add_argument("--json", action="store_true", help="print JSON")
    r.set_defaults(run=run_rl)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ArgumentError(f"--size: {text!r} is not WxH (e.g. 32x32)") from None
    return w, h


def run_rl(args: argparse.Namespace) -> int:
    from qnav.bench.rl import RLBenchConfig, bench_rl, format_rl

    base = QUICK if args.quick else {}
    d = RLBenchConfig()

    def pick(name: str, default: object) -> object:
        given = getattr(args, name)
        return given if given is not None else base.get(name, default)

    if len(set(args.agents)) != len(args.agents):
        raise ArgumentError(f"--agents: {' '.join(args.agents)} names an agent twice")
    seeds = int(pick("seeds", len(d.seeds)))  # type: ignore[call-overload]
    if seeds < 1 or args.seed < 0:
        raise ArgumentError("--seed must be >= 0 and --seeds at least 1")
    steps = pick("steps", None)
    size = pick("size", f"{d.size[0]}x{d.size[1]}")
    config = RLBenchConfig(
        train_maps=int(pick("train_maps", d.train_maps)),  # type: ignore[call-overload]
        eval_maps=int(pick("eval_maps", d.eval_maps)),  # type: ignore[call-overload]
        pairs=int(pick("pairs", d.pairs)),  # type: ignore[call-overload]
        size=_size(str(size)),
        density=args.density,
        steps=None if steps is None else int(steps),  # type: ignore[call-overload]
        seeds=tuple(range(args.seed, args.seed + seeds)),
        agents=tuple(args.agents),
        escape=args.escape,
        regime=args.regime,
    )
    bench = bench_rl(config, progress=None if args.json else lambda m: print(f"  {m} ...", file=sys.stderr))
    print(json_text(bench.to_dict(), indent=2) if args.json else format_rl(bench))
    return 0
