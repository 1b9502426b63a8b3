"""network.precision / train.compile "auto": bf16 and compiled networks only where the device
multiplies bf16 natively (an AVX2 CPU emulates bf16 ~100x slower than fp32), resolved per machine."""

import pytest
import torch

from hacman_drake.learning import hardware
from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.networks import autocast


@pytest.fixture
def native(monkeypatch):
    """Set what this 'machine' has: native(True) / native(False)."""
    def set_native(value: bool) -> None:
        monkeypatch.setattr(hardware, "native_bf16", lambda device_type: value)
    return set_native


def test_the_named_configs_leave_precision_and_compile_to_the_machine():
    for name in ("cpu", "paper"):
        cfg = named_config(name)
        assert (cfg.network.precision, cfg.train.compile) == ("auto", "auto")
    small = named_config("cpu-small")
    assert (small.network.precision, small.train.compile) == ("fp32", False)


@pytest.mark.parametrize("has_bf16, precision, compiled", [(True, "bf16", True), (False, "fp32", False)])
def test_auto_is_bf16_and_compiled_only_with_native_bf16(native, has_bf16, precision, compiled):
    native(has_bf16)
    assert hardware.resolve_precision("auto", "cpu") == precision
    assert hardware.resolve_compile("auto", "auto", "cpu") is compiled
    with autocast(torch.device("cpu"), "auto"):
        assert torch.is_autocast_enabled("cpu") is has_bf16
        y = torch.ones(4, 4) @ torch.ones(4, 4)
    assert y.dtype == (torch.bfloat16 if has_bf16 else torch.float32)
    assert hardware.describe("auto", "auto", "cpu").startswith(f"{precision} {'compiled' if compiled else 'eager'}")


def test_explicit_settings_are_kept_and_emulated_bf16_is_warned_about(native):
    native(False)
    assert hardware.resolve_precision("bf16", "cpu") == "bf16"  # a checkpoint evaluates as it was trained
    assert hardware.resolve_compile(True, "fp32", "cpu") is True
    with pytest.warns(UserWarning, match="emulated"):
        assert hardware.warn_if_emulated("bf16", "cpu")
    native(True)
    assert not hardware.warn_if_emulated("bf16", "cpu")
    assert not hardware.warn_if_emulated("auto", "cpu")


def test_bad_values_fail_with_the_allowed_ones():
    with pytest.raises(ValueError, match="fp32, bf16, auto"):
        apply_overrides(named_config("cpu"), ["network.precision=fp16"])
    with pytest.raises(ValueError, match="train.compile"):
        apply_overrides(named_config("cpu"), ["train.compile=sometimes"])
    with pytest.raises(ValueError, match="network.precision"):
        hardware.resolve_precision("fp16", "cpu")


def test_this_machine_is_probed_once_and_consistently():
    first = hardware.native_bf16("cpu")
    assert hardware.native_bf16("cpu") is first and isinstance(first, bool)
    assert hardware.native_bf16("cuda") is (torch.cuda.is_available() and torch.cuda.is_bf16_supported())
