"""``qnav compile``: compile every kernel into numba's cache now, with a line per step, so that
the commands run afterwards find them ready (``make install`` runs it)."""

from __future__ import annotations

import argparse
import sys
import time


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compile")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from qnav.compiling import compile_seconds
    from qnav.evaluate.warmup import warm_steps

    steps = warm_steps()
    t0 = time.perf_counter()
    for i, (label, step) in enumerate(steps, 1):
        c0, s0 = compile_seconds(), time.perf_counter()
        step()
        took, compiled = time.perf_counter() - s0, compile_seconds() - c0
        if not args.log_quiet:
            state = f"compiled in {compiled:.1f} s" if compiled > 0 else f"cached ({took:.1f} s)"
            print(f"qnav compile: [{i}/{len(steps)}] {label}: {state}", file=sys.stderr, flush=True)
    print(f"qnav compile: {len(steps)} steps, {time.perf_counter() - t0:.1f} s; the kernels are cached")
    return 0
