"""What the device does natively, and the precision and compile settings that follow from it.

bf16 autocast is a 3-4x lever where the hardware multiplies bf16 (AMX or AVX512-BF16 on x86 CPUs,
tensor cores on CUDA) and a trap where it does not: on an AVX2-only AMD EPYC, a 4096x1024x1024
bf16 matmul on 2 threads ran at 1 GFLOP/s against 178 in fp32, and a `cpu` update in bf16 took
1.49 s against 0.16 s in fp32 eager (scripts/bench_learner.py, 2026-12-22). So the named configs
say "auto" and each machine resolves it here; an explicit "bf16" is kept (a checkpoint evaluates
as it was trained) but warned about where it is emulated.
"""

from __future__ import annotations

import functools
import warnings

import torch

from hacman_drake.learning.configs import PRECISIONS


@functools.lru_cache(maxsize=None)
def native_bf16(device_type: str) -> bool:
    """True where bf16 matmuls run in hardware on this device type ("cpu" or "cuda")."""
    if device_type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if device_type != "cpu":
        return False
    probes = [getattr(torch.cpu, name, None) for name in ("_is_amx_tile_supported", "_is_avx512_bf16_supported")]
    if any(p is not None for p in probes):
        return any(bool(p()) for p in probes if p is not None)
    try:  # an older torch without the probes: the kernel's CPU flags
        with open("/proc/cpuinfo") as f:
            flags = next((line.split(":", 1)[1].split() for line in f if line.startswith("flags")), [])
    except OSError:
        return False
    return "amx_bf16" in flags or "avx512_bf16" in flags


def resolve_precision(precision: str, device: torch.device | str) -> str:
    """The precision a network pass runs in: "auto" is bf16 where the device has it natively."""
    if precision not in PRECISIONS:
        raise ValueError(f"network.precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
    if precision != "auto":
        return precision
    return "bf16" if native_bf16(torch.device(device).type) else "fp32"


def resolve_compile(compile_setting: bool | str, precision: str, device: torch.device | str) -> bool:
    """Whether to torch.compile the networks: "auto" compiles where it was measured to pay.

    Compiled bf16 `cpu` updates were 1.5x faster on an AMX Xeon (casts fused away); compiled fp32
    ones were 0.74x on an AVX2 EPYC (scripts/bench_learner.py --ab-compile), so "auto" compiles on
    CUDA and under bf16, and leaves fp32 CPU networks eager.
    """
    if compile_setting == "auto":
        dev = torch.device(device)
        return dev.type == "cuda" or resolve_precision(precision, dev) == "bf16"
    if not isinstance(compile_setting, bool):
        raise ValueError(f"train.compile must be true, false or 'auto', got {compile_setting!r}")
    return compile_setting


def warn_if_emulated(precision: str, device: torch.device | str) -> bool:
    """Warn (and return True) when an explicit bf16 would run emulated, ~100x slower than fp32."""
    dev = torch.device(device)
    if precision == "bf16" and not native_bf16(dev.type):
        warnings.warn(f"network.precision=bf16 on a {dev.type} without native bf16 matmuls: emulated, about 100x "
                      "slower than fp32 here; --set network.precision=auto (or fp32) picks fp32 on this machine",
                      stacklevel=2)
        return True
    return False


def describe(precision: str, compile_setting: bool | str, device: torch.device | str) -> str:
    """One line for logs: the settings as resolved on this machine, e.g. 'fp32 eager (auto; no native bf16)'."""
    dev = torch.device(device)
    p = resolve_precision(precision, dev)
    c = resolve_compile(compile_setting, precision, dev)
    why = [f"precision {precision}"] if precision == "auto" else []
    if compile_setting == "auto":
        why.append("compile auto")
    native = "native bf16" if native_bf16(dev.type) else "no native bf16"
    return f"{p} {'compiled' if c else 'eager'} ({'; '.join(why + [native])})"
