"""A training progress bar for a terminal, and plain progress lines for logs.

Pass an instance as ``progress`` to :meth:`SymbolGrounder.fit`.  On a terminal it redraws
one line (at most ten times a second); elsewhere (a log file, CI) it writes a line every
tenth of the epochs, so logs stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from probplan_grounding.training import EpochReport

BAR = 24  # characters


class ProgressBar:
    def __init__(self, stream: TextIO = sys.stderr) -> None:
        self.stream = stream
        self.terminal = stream.isatty()
        self.drawn = 0.0

    def __call__(self, report: EpochReport) -> None:
        line = describe(report)
        if self.terminal:
            now = time.monotonic()
            if now - self.drawn >= 0.1 or report.epoch == report.epochs:
                self.drawn = now
                filled = BAR * report.epoch // report.epochs
                self.stream.write(f"\r[{'#' * filled}{' ' * (BAR - filled)}] {line}\x1b[K")
                self.stream.flush()
        elif report.epoch % max(1, report.epochs // 10) == 0:
            self.stream.write(line + "\n")

    def close(self) -> None:
        if self.terminal and self.drawn:
            self.stream.write("\n")


def describe(report: EpochReport) -> str:
    text = f"epoch {report.epoch}/{report.epochs}  train loss {report.train_loss:.4f}"
    if report.validation_loss is not None and report.validation_errors is not None:
        text += (
            f"  validation loss {report.validation_loss:.4f}, "
            f"wrong atoms {100 * report.validation_errors:.2f} %"
        )
    return text + f"  (kept epoch {report.best_epoch})  {report.seconds:.1f} s"
