"""Process settings for the learner: glibc malloc tunables.

Every update allocates and frees tensors of tens to hundreds of MB. glibc serves those with
mmap and returns them on free, so each update paid the kernel for fresh zeroed pages again:
at 800 points 27k-240k minor page faults per update, a third of the time in one measurement.
With mmap off and no trimming, freed blocks stay in the heap and are reused. The replay buffer
allocates its arrays with an anonymous mmap of its own (see replay_buffer), so it still costs
only the pages it fills.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_MAX = -1, -2, -4
_done = False


def tune_allocator() -> bool:
    """Keep freed memory in the heap for reuse (Linux/glibc only; idempotent). True if applied."""
    global _done
    if _done:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        ok = (libc.mallopt(_M_MMAP_MAX, 0) == 1 and libc.mallopt(_M_TRIM_THRESHOLD, 2**31 - 1) == 1
              and libc.mallopt(_M_TOP_PAD, 64 << 20) == 1)
    except (OSError, AttributeError):
        return False
    _done = ok
    return ok
