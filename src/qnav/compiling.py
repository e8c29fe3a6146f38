"""numba's compilation, seen from qnav: a clock of the time spent compiling, the one-line notice
on the first compilation of a run, and a record of what each kernel cost.

The kernels are compiled on their first call (``cache=True`` keeps the machine code in numba's
cache, so that happens once per machine). Each real compilation (a cache miss) is one
``numba:compile`` event; loading from the cache is none. Listening to these events, with
numba's own event API, gives three things without a guess:

- :func:`compile_seconds`: seconds spent compiling so far in this process. A timed section reads
  it before and after and leaves the difference out (:func:`~qnav.evaluate.timing.timed_plan`),
  so a reported time never includes compilation.
- :func:`announce_compiling`: a line on stderr when the first compilation starts (the cache was
  cold for a kernel the command uses), and how long compiling took at the end.
- :func:`compile_record`: each kernel's own compile time, callees it compiled left out.

numba is not imported here: the listener is installed when numba has been imported (at once if
it already is, else just after its import), so a command that needs no kernel stays light.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
import threading
import time
from collections.abc import Callable
from types import ModuleType
from typing import Any, TextIO

_lock = threading.Lock()
_total = 0.0  # seconds compiling, outermost compilations only
_record: dict[str, float] = {}  # kernel -> own CPU seconds (steadier than wall on a busy machine)
# per open compilation: [wall start, CPU start, CPU seconds spent compiling callees]
_stack: list[list[float]] = []
_on_first: list[Callable[[], None]] = []  # run once, at the next compilation's start
_installed = False


def _kernel_name(event: Any) -> str:
    dispatcher = (event.data or {}).get("dispatcher")
    py_func = getattr(dispatcher, "py_func", None)
    if py_func is None:
        return "?"
    return f"{py_func.__module__}.{py_func.__qualname__}"


def _listener() -> Any:
    from numba.core import event

    class _Clock(event.Listener):  # type: ignore[misc]
        def on_start(self, ev: Any) -> None:
            with _lock:
                _stack.append([time.perf_counter(), time.process_time(), 0.0])
                hooks = list(_on_first)
                _on_first.clear()
            for hook in hooks:
                hook()

        def on_end(self, ev: Any) -> None:
            global _total
            with _lock:
                if not _stack:
                    return
                wall0, cpu0, inner_cpu = _stack.pop()
                wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
                name = _kernel_name(ev)
                _record[name] = _record.get(name, 0.0) + cpu - inner_cpu
                if _stack:
                    _stack[-1][2] += cpu
                else:
                    _total += wall

    return _Clock()


def _install() -> None:
    global _installed
    if _installed:
        return
    _installed = True
    from numba.core import event

    event.register("numba:compile", _listener())


class _AfterNumba(importlib.abc.MetaPathFinder):
    """Installs the listener once numba's own import has finished."""

    def find_spec(self, fullname: str, path: Any, target: ModuleType | None = None) -> Any:
        if fullname != "numba":
            return None
        sys.meta_path.remove(self)
        spec = importlib.machinery.PathFinder.find_spec(fullname, path)
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run = loader.exec_module

        def exec_module(module: ModuleType) -> None:
            run(module)
            _install()

        loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def listen() -> None:
    """Start the clock: now if numba is loaded, else right after it is."""
    if _installed:
        return
    if "numba" in sys.modules:
        _install()
    elif not any(isinstance(f, _AfterNumba) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterNumba())


def compile_seconds() -> float:
    """Seconds numba has spent compiling qnav's (and any) kernels in this process since
    :func:`listen`; 0.0 while nothing was compiled."""
    listen()
    with _lock:
        return _total


def compile_record() -> dict[str, float]:
    """Each compiled kernel (``module.function``) and its own compile CPU seconds, callees
    left out (the same kernel compiled for two signatures counts both)."""
    with _lock:
        return dict(_record)


def announce_compiling(stream: TextIO | None = None) -> Callable[[], None]:
    """Say on ``stream`` (stderr) when the next compilation starts; returns a function that,
    called at the end of the command, says how long compiling took since (if it did)."""
    out = stream if stream is not None else sys.stderr
    before = compile_seconds()

    def first() -> None:
        print(
            "qnav: compiling its kernels (first run only, up to a minute or two; "
            "`qnav compile` does it up front)...",
            file=out,
            flush=True,
        )

    with _lock:
        _on_first.append(first)

    def done() -> None:
        with _lock:
            if first in _on_first:
                _on_first.remove(first)
            spent = _total - before
        if spent > 0:
            print(f"qnav: compiled in {spent:.1f} s (cached for the next runs)", file=out, flush=True)

    return done
