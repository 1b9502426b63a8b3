"""What the benchmark scripts share (they run as `python scripts/NAME.py`, so this imports as `benchlib`)."""

from __future__ import annotations

import os


def pin_to_one_core() -> None:
    """Run on one core, as the env-speed goals are stated; a no-op where affinity is not supported."""
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    except (AttributeError, OSError):
        pass
