"""Process settings for the learner: glibc malloc tunables, and the machine an eval records.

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


def machine_summary() -> dict:
    """What an eval ran on: its final distances repeat bit for bit on one machine, and may differ
    in a few episodes on another (the learning README, Repeatability), so results.json says which."""
    import os
    import platform

    import torch

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "torch": torch.__version__,
            "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(), "torch_threads": torch.get_num_threads(),
            "cuda": torch.cuda.get_device_name() if torch.cuda.is_available() else None}
