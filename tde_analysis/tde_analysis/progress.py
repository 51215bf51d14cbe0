"""One progress bar for every command line tool: redrawn in place on a terminal, a line per
quarter in a log file."""

from __future__ import annotations

import sys


class ProgressLine:
    def __init__(self, label: str = "", width: int = 30, stream=None):
        self.label, self.width = label, width
        self.stream = sys.stderr if stream is None else stream
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._quarter = -1

    def update(self, fraction: float, suffix: str = "") -> None:
        fraction = min(max(fraction, 0.0), 1.0)
        if not self.tty and int(fraction * 4) == self._quarter:
            return
        self._quarter = int(fraction * 4)
        bar = "#" * int(self.width * fraction)
        line = f"{self.label} [{bar:<{self.width}}] {fraction * 100:5.1f} %  {suffix}".rstrip()
        self.stream.write(("\r" + line[:120].ljust(120)) if self.tty else line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
