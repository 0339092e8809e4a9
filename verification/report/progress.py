"""Progress lines on the terminal while a report runs: what is running, and since when."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Prints ``[  12.3 s] message`` lines, the time counted from construction.

    ``stream`` defaults to stdout; each line is flushed so a pipe or CI log shows it at once.
    """

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream if stream is not None else sys.stdout
        self._start = time.perf_counter()

    @property
    def elapsed_s(self) -> float:
        """Wall time since this progress was made [s]."""
        return time.perf_counter() - self._start

    def line(self, message: str) -> None:
        """One progress line, prefixed by the elapsed time."""
        self._stream.write(f"[{self.elapsed_s:7.1f} s] {message}\n")
        self._stream.flush()
