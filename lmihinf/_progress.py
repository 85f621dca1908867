"""A one-line text progress display on stderr (no dependency).

Long steps of the main job (the symbolic derivation, the simulation) and of ``lmihinf
synth`` (a design that takes long) report through a :class:`Progress`; ``enabled=False``
makes every call a no-op so that library users and tests see nothing.
"""

from __future__ import annotations

import shutil
import sys
import threading
import time

__all__ = ["Progress"]


class Progress:
    """Print ``label: fraction, elapsed`` on one stderr line, rate-limited.

    Parameters
    ----------
    enabled : bool
        False: every method does nothing.
    stream : file-like, optional
        Defaults to ``sys.stderr`` (looked up at call time, so pytest's capture works).
    min_interval : float
        Minimum seconds between two redraws.
    """

    def __init__(self, enabled=True, stream=None, min_interval=0.25):
        self.enabled = bool(enabled)
        self._stream = stream
        self._min_interval = float(min_interval)
        self._last = -float("inf")
        self._label = ""
        self._t0 = time.perf_counter()
        self._open = False
        self._width = 0
        # the redraw thread of a long step (lmihinf synth) and the main thread's warnings
        self._lock = threading.RLock()

    @property
    def stream(self):
        return self._stream if self._stream is not None else sys.stderr

    def start(self, label, t0=None):
        """Begin a step called ``label`` (that began at ``time.perf_counter()`` ``t0``, default now)."""
        if not self.enabled:
            return
        with self._lock:
            self._finish_line()
            self._label = label
            self._t0 = time.perf_counter() if t0 is None else float(t0)
            self._last = -float("inf")
            self._width = len(label) + 4
            self.stream.write(f"{label} ...")
            self.stream.flush()
            self._open = True

    def update(self, done, total, unit=""):
        """Report ``done`` out of ``total`` (redrawn at most every ``min_interval`` s)."""
        if not self.enabled:
            return
        with self._lock:
            now = self._due(force=done >= total)
            if now is None:
                return
            frac = 0.0 if total <= 0 else min(1.0, done / total)
            bar = "#" * int(20 * frac) + "-" * (20 - int(20 * frac))
            self._redraw(f"{self._label}: [{bar}] {done:.4g}/{total:.4g}{unit} ({now - self._t0:.1f} s)")
            self._open = True

    def elapsed(self, detail=""):
        """Redraw the current step with its elapsed time only (a step of unknown length),
        after ``detail`` (what it is doing now) if given; the line is cut to the
        terminal's width (a wrapped line would not be redrawn in place)."""
        if not self.enabled:
            return
        with self._lock:
            now = self._due()
            if now is None:
                return
            clock = f"{now - self._t0:.1f} s"
            room = shutil.get_terminal_size((120, 24)).columns - 1 - len(self._label) - len(clock) - 4
            if len(detail) > room:
                detail = detail[:max(room - 3, 0)] + "..."
            self._redraw(f"{self._label}: {detail + ', ' if detail else ''}{clock}")
            self._open = True

    def break_line(self):
        """End an open line (so that another message, e.g. a warning, starts on its own)."""
        if self.enabled:
            with self._lock:
                self._finish_line()

    def done(self, message=""):
        """End the current step, printing its wall time and an optional message."""
        if not self.enabled:
            return
        with self._lock:
            extra = f", {message}" if message else ""
            self._redraw(f"{self._label}: done in {time.perf_counter() - self._t0:.2f} s{extra}", pad=20)
            self.stream.write("\n")
            self.stream.flush()
            self._open = False

    def note(self, message):
        """Print a line of its own."""
        if not self.enabled:
            return
        with self._lock:
            self._finish_line()
            self.stream.write(message + "\n")
            self.stream.flush()

    def _due(self, force=False):
        """The time now when a redraw is due (``min_interval`` since the last, or ``force``),
        else None."""
        now = time.perf_counter()
        if now - self._last < self._min_interval and not force:
            return None
        self._last = now
        return now

    def _redraw(self, line, pad=0):
        """``line`` over the current one, blanking what a longer previous line leaves behind."""
        self.stream.write("\r" + line + " " * max(pad, self._width - len(line)))
        self._width = len(line)
        self.stream.flush()

    def _finish_line(self):
        if self._open:
            self.stream.write("\n")
            self._open = False
