"""A dependency-free progress bar for the command line, drawn on stderr.

It stays silent for work that ends within ``delay`` seconds, and draws only on a terminal
(unless forced), so logs and captured output see nothing. A background thread redraws it, so
the elapsed time keeps moving while one long step runs (the simulator releases the GIL).
"""

from __future__ import annotations

import sys
import threading
import time
from types import TracebackType
from typing import TextIO


class Progress:
    """``total`` steps; call :meth:`start` with a label before each step and :meth:`close`
    (or use it as a context manager) at the end."""

    def __init__(
        self,
        total: int,
        *,
        stream: TextIO | None = None,
        enabled: bool | None = None,
        delay: float = 1.0,
        width: int = 24,
        interval: float = 0.2,
    ) -> None:
        self.total = max(1, total)
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.delay = delay
        self.width = width
        self.interval = interval
        self.done = 0
        self.label = ""
        self._t0 = time.monotonic()
        self._drawn = False
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if self.enabled:
            self._thread = threading.Thread(target=self._tick, name="stewart-progress", daemon=True)
            self._thread.start()

    def start(self, label: str) -> None:
        """Marks the beginning of the next step."""
        self.label = label
        self._draw()

    def advance(self, n: int = 1) -> None:
        """Marks ``n`` steps done."""
        self.done = min(self.total, self.done + n)
        self._draw()

    def line(self) -> str:
        """The bar as text, e.g. ``[#######.........]  3/8  case2  2.4 s``."""
        filled = int(round(self.width * self.done / self.total))
        bar = "#" * filled + "." * (self.width - filled)
        elapsed = time.monotonic() - self._t0
        count = f"{self.done:>{len(str(self.total))}}/{self.total}"
        return f"[{bar}] {count}  {self.label}  {elapsed:.1f} s"

    def _draw(self) -> None:
        if not self.enabled or time.monotonic() - self._t0 < self.delay:
            return
        with self._lock:
            self.stream.write("\r" + self.line().ljust(79)[:120])
            self.stream.flush()
            self._drawn = True

    def _tick(self) -> None:
        while not self._stop.wait(self.interval):
            self._draw()

    def close(self) -> None:
        """Stops the redraws and ends the bar's line, if one was drawn."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        with self._lock:
            if self._drawn:
                self.stream.write("\r" + self.line().ljust(79)[:120] + "\n")
                self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
