"""Progress reporting for long stages: a tqdm bar on a terminal, silence elsewhere.

Stages receive a plain callable ``progress(fraction_done, message)`` (docs/architecture.md);
this module adapts it to tqdm so stages need not know about terminals.
"""
from __future__ import annotations

import sys
import time
from typing import Callable


class Progress:
    """Context manager yielding ``progress(fraction, message)`` for one stage."""

    def __init__(self, label: str, enabled: bool | None = None, stream=None):
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = (self.stream.isatty() if enabled is None else enabled)
        self._bar = None
        self._last = 0.0

    def __enter__(self) -> Callable[[float, str], None]:
        if self.enabled:
            from tqdm import tqdm
            self._bar = tqdm(total=1000, desc=self.label, file=self.stream, leave=False,
                             bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining} {postfix}")
        return self.update

    def update(self, fraction: float, message: str = "") -> None:
        if self._bar is None:
            return
        now = time.monotonic()
        if now - self._last < 0.1 and fraction < 1.0:
            return
        self._last = now
        n = int(max(0.0, min(1.0, fraction)) * 1000)
        self._bar.update(n - self._bar.n)
        if message:
            self._bar.set_postfix_str(message, refresh=False)

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.close()
