"""Progress of long stages (Q-learning episodes, network epochs, hybrid cycles, suite jobs),
with counts and an estimate of the time left.

The library talks to a :class:`Meter`: ``meter.stage(label, total, unit)`` opens a
:class:`Stage`, whose ``update(done)`` reports the count so far and ``close()`` ends it. The
base :class:`Meter` shows nothing (what library callers get by default); the command line picks
one with :func:`meter_for` by where stderr goes:

- a terminal: :class:`BarMeter`, one line redrawn in place (at most 10 times a second);
- anything else (a pipe, a log file, CI): :class:`LineMeter`, a one-line status when a stage
  starts, every ``every_seconds`` (10 s) or every ``every_share`` (10 %) of its total, and when
  it ends, e.g. ``train: q-learning 1200/5000 episodes, 12 s, eta 38 s``.

A stage whose end is a rule (convergence, early stopping, stable cycles) names its ``total`` as a
cap and says so (``until="converged"``). Its time left is unknown (the time to the cap would be a
bound, often hours off: 20 hybrid cycles capped, 3 run), so it shows its rate so far instead
(``85 episodes/s``, ``12 s per cycle``), never an ETA.

From Python, :class:`LogMeter` gives the same status lines as ``INFO`` records of a logger
(what the library's long calls use when given no meter), and :func:`meter_for` a bar or lines on
stderr when asked.

This module imports nothing of qnav, so every floor may use it. :class:`ProgressHandler` is the
logging handler the command line puts on stderr: it clears a drawn bar before a log line so the
two do not mix. The library itself adds no handler (``qnav`` has a ``NullHandler``).
"""

from __future__ import annotations

import logging
import shutil
import sys
import time
from typing import TextIO

#: Seconds between two redraws of a terminal bar.
BAR_REDRAW_SECONDS = 0.1
#: Width of the bar's filled part, in characters.
BAR_WIDTH = 20


def format_seconds(seconds: float) -> str:
    """``seconds`` as ``12 s``, ``3 min 05 s`` or ``2 h 07 min``."""
    s = max(0, round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Stage:
    """One stage's count: ``update(done)`` with the units done so far (not an increment), then
    ``close()``. Also a context manager that closes on exit. The base class records the count
    and shows nothing; subclasses draw it in :meth:`_show`."""

    def __init__(
        self,
        label: str,
        total: int | None,
        unit: str,
        until: str = "",
        prefix: str = "",
        stream: TextIO | None = None,
    ) -> None:
        self.label, self.total, self.unit, self.until, self.prefix = label, total, unit, until, prefix
        self.stream = stream
        self.done = 0
        self.note = ""
        self.started = time.monotonic()
        self.closed = False
        # The first update's time and count: the rate is measured from there, so a slow start
        # (compiling the training loop, loading data) does not inflate the estimate.
        self._first: tuple[float, int] | None = None

    def update(self, done: int, note: str = "") -> None:
        """``done`` units so far; ``note`` a short figure shown beside the count (e.g. states)."""
        self.done, self.note = done, note or self.note
        if self._first is None and done > 0:
            self._first = (time.monotonic(), done)
        self._show(final=False)

    def advance(self, n: int = 1, note: str = "") -> None:
        """``n`` more units done."""
        self.update(self.done + n, note)

    def close(self, note: str = "") -> None:
        """End the stage (once); ``note`` says how it ended, e.g. ``converged`` (default: the
        ``until`` rule when it ended before its total, else ``done``)."""
        if self.closed:
            return
        self.closed = True
        ended_early = self.until and self.total is not None and self.done < self.total
        self.note = note or (self.until if ended_early else "")
        self._show(final=True)

    def __enter__(self) -> Stage:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def elapsed(self) -> float:
        return time.monotonic() - self.started

    def rate(self) -> float | None:
        """Units per second since the first update (the whole stage's rate until a second one);
        ``None`` before the first unit."""
        if self.done <= 0 or self._first is None:
            return None
        t1, d1 = self._first
        if self.done > d1:
            return (self.done - d1) / max(time.monotonic() - t1, 1e-9)
        return self.done / max(self.elapsed, 1e-9)

    def eta(self) -> float | None:
        """Seconds left at :meth:`rate`; ``None`` before the first unit, without a total, or
        for a stage that ends by a rule (``until``: when is unknown, the cap only bounds it)."""
        rate = self.rate()
        if self.total is None or self.until or rate is None:
            return None
        return max(0, self.total - self.done) / rate

    def rate_text(self) -> str:
        """The rate for people: ``85 episodes/s`` when fast, ``12 s per cycle`` when slow."""
        rate = self.rate()
        if rate is None:
            return ""
        if rate >= 1:
            return f"{rate:,.0f} {self.unit}/s"
        return f"{format_seconds(1 / rate)} per {self.unit.removesuffix('s')}"

    def status(self, final: bool = False, short: bool = False) -> str:
        """The one-line status: ``prefix label done/total unit (cap; until ...), 12 s, eta 38 s``;
        ``short`` leaves out the ``(cap; until ...)`` (a bar's line is narrow; ``eta <=`` says it)."""
        count = f"{self.done}/{self.total}" if self.total is not None else f"{self.done}"
        text = f"{self.prefix}{self.label} {count} {self.unit}"
        if self.until and not final and not short:
            text += f" (cap; until {self.until})"
        text += f", {format_seconds(self.elapsed)}"
        eta = self.eta()
        if not final and eta is not None:
            text += f", eta {format_seconds(eta)}"
        elif not final and self.until and self.rate_text():
            text += f", {self.rate_text()}"
        if final:
            text += ", done" if not self.note else ""
        if self.note:
            text += f", {self.note}"
        return text

    def _show(self, final: bool) -> None:
        """Draw the count (nothing here)."""


class Meter:
    """Opens stages; this base shows nothing (the library's default). ``prefix`` starts every
    status line (e.g. ``"train: "``)."""

    stage_class: type[Stage] = Stage

    def __init__(self, stream: TextIO | None = None, prefix: str = "") -> None:
        self.stream, self.prefix = stream, prefix

    def stage(self, label: str, total: int | None, unit: str, *, until: str = "", note: str = "") -> Stage:
        """A new stage of ``total`` ``unit`` (``None``: unknown); with ``until``, ``total`` is a
        cap and the stage ends earlier when that rule holds (``"converged"``); ``note`` is shown
        beside the count until an update brings another."""
        stage = self.stage_class(label, total, unit, until, self.prefix, self.stream)
        stage.note = note
        self._adopt(stage)
        stage._show(final=False)
        return stage

    def _adopt(self, stage: Stage) -> None:
        """Give a new stage what this meter's kind needs before its first line (nothing here)."""

    def say(self, message: str) -> None:
        """One line of news beside the stages (e.g. a resumed suite's jobs done before)."""
        if self.stream is not None:
            _clear_bar()
            print(f"{self.prefix}{message}", file=self.stream, flush=True)


class LineStage(Stage):
    """A stage printed as whole lines: at its start, every ``every_seconds`` or ``every_share``
    of its total, and at its end."""

    every_seconds = 10.0
    every_share = 0.1
    _last_time: float | None = None
    _last_done = 0

    def _show(self, final: bool) -> None:
        now = time.monotonic()
        if not final and self.total is not None and self.done >= self.total:
            return  # the closing line says it
        if not final and self._last_time is not None:
            step = None if not self.total else max(1, int(self.total * self.every_share))
            due = now - self._last_time >= self.every_seconds
            if not due and (step is None or self.done - self._last_done < step):
                return
        self._last_time, self._last_done = now, self.done
        self._emit(self.status(final))

    def _emit(self, text: str) -> None:
        if self.stream is not None:
            print(text, file=self.stream, flush=True)


class LineMeter(Meter):
    """Periodic one-line status, for a stderr that is not a terminal."""

    stage_class = LineStage


#: The logger :class:`LogMeter` writes to unless given another.
PROGRESS_LOGGER = "qnav.progress"


class LogStage(LineStage):
    """A :class:`LineStage` whose lines are ``INFO`` records of its meter's logger."""

    logger: logging.Logger = logging.getLogger(PROGRESS_LOGGER)

    def _emit(self, text: str) -> None:
        self.logger.info("%s", text)


class LogMeter(Meter):
    """Status lines as ``INFO`` log records (``logging.basicConfig(level=logging.INFO)`` shows
    them): what a library call reports through when the caller gave no meter."""

    stage_class = LogStage

    def __init__(self, logger: logging.Logger | None = None, prefix: str = "") -> None:
        super().__init__(None, prefix)
        self.logger = logger or logging.getLogger(PROGRESS_LOGGER)

    def _adopt(self, stage: Stage) -> None:
        stage.logger = self.logger  # type: ignore[attr-defined]

    def say(self, message: str) -> None:
        self.logger.info("%s%s", self.prefix, message)


_active_bar: BarStage | None = None


def _clear_bar() -> None:
    """Wipe the drawn bar's line, if any (it is drawn again at its next update)."""
    if _active_bar is not None:
        _active_bar.clear()


class BarStage(Stage):
    """A stage drawn as one terminal line redrawn in place, wiped when it ends."""

    _drawn_at = -1.0
    _drawn = False

    def _show(self, final: bool) -> None:
        global _active_bar
        if self.stream is None:
            return
        if final:
            self.clear()
            if _active_bar is self:
                _active_bar = None
            return
        now = time.monotonic()
        if self._drawn and now - self._drawn_at < BAR_REDRAW_SECONDS:
            return
        if _active_bar is not None and _active_bar is not self:
            _active_bar.clear()
        _active_bar = self
        self._drawn_at, self._drawn = now, True
        width = shutil.get_terminal_size((80, 24)).columns - 1
        self.stream.write("\r" + self.line()[:width] + "\x1b[K")
        self.stream.flush()

    def line(self) -> str:
        """The bar: the status with a filled part when the total is known."""
        text = self.status(short=True)
        if self.total:
            filled = min(BAR_WIDTH, BAR_WIDTH * self.done // self.total)
            bar = "#" * filled + "-" * (BAR_WIDTH - filled)
            head = f"{self.prefix}{self.label} "
            text = f"{head}[{bar}] {text[len(head) :]}"
        return text

    def clear(self) -> None:
        if self._drawn and self.stream is not None:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._drawn = False


class BarMeter(Meter):
    """A bar redrawn in place, for a stderr that is a terminal."""

    stage_class = BarStage


def meter_for(stream: TextIO | None = None, *, enabled: bool = True, prefix: str = "") -> Meter:
    """The meter for ``stream`` (default stderr): a bar on a terminal, status lines otherwise,
    nothing when not ``enabled``."""
    stream = stream if stream is not None else sys.stderr
    if not enabled:
        return Meter()
    try:
        tty = stream.isatty()
    except (AttributeError, ValueError):  # a closed or odd stream
        tty = False
    return (BarMeter if tty else LineMeter)(stream, prefix)


def chosen_meter(meter: Meter | bool | None, prefix: str = "", logger: logging.Logger | None = None) -> Meter:
    """A library call's meter from its ``meter`` argument: ``None`` (or ``False``) reports
    through ``logging`` (:class:`LogMeter` on ``logger``), ``True`` draws on stderr
    (:func:`meter_for`), and a meter is used as given."""
    if meter is True:
        return meter_for(prefix=prefix)
    if isinstance(meter, Meter):
        return meter
    return LogMeter(logger, prefix)


class ProgressHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """A stderr log handler that wipes a drawn progress bar before writing a record."""

    def emit(self, record: logging.LogRecord) -> None:
        _clear_bar()
        super().emit(record)


#: Log format of the command line: ``INFO qnav.learn.qlearning: ...``.
LOG_FORMAT = "%(levelname)s %(name)s: %(message)s"


def log_level(verbose: int, quiet: bool) -> int:
    """The level of ``-v`` given ``verbose`` times and ``-q``: WARNING by default, INFO with one
    ``-v``, DEBUG with two; ``-q`` keeps WARNING (and turns progress off)."""
    if quiet or verbose <= 0:
        return logging.WARNING
    return logging.INFO if verbose == 1 else logging.DEBUG


def install_handler(level: int, stream: TextIO | None = None) -> logging.Handler:
    """Put a :class:`ProgressHandler` on the ``qnav`` logger at ``level``; returns it, for
    :func:`remove_handler` (the command line calls both around a run, so in-process runs do not
    stack handlers)."""
    handler = ProgressHandler(stream if stream is not None else sys.stderr)
    handler.setFormatter(logging.Formatter(LOG_FORMAT))
    logger = logging.getLogger("qnav")
    logger.addHandler(handler)
    logger.setLevel(level)
    return handler


def remove_handler(handler: logging.Handler) -> None:
    """Undo :func:`install_handler`."""
    logger = logging.getLogger("qnav")
    logger.removeHandler(handler)
    logger.setLevel(logging.NOTSET)
