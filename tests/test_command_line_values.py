"""`--set` and `--env-opt` values: YAML, plus the exponent numbers YAML 1.1 leaves as strings."""

import math

import pytest

from hacman_drake.cli_args import env_opts
from hacman_drake.config_checks import command_line_value
from hacman_drake.learning.configs import apply_overrides, named_config


@pytest.mark.parametrize("raw, value", [
    ("5", 5), ("0.002", 0.002), ("1e-4", 1e-4), ("1e9", 1e9), ("-3E2", -300.0), ("true", True),
    ("[0.8, 1.2]", [0.8, 1.2]), ("single-cube", "single-cube"), ("6d", "6d"),
])
def test_command_line_values(raw, value):
    assert command_line_value(raw) == value


def test_nan_is_read_as_a_number_for_the_range_checks_to_refuse():
    assert math.isnan(command_line_value("nan"))


def test_set_and_env_opt_take_exponent_numbers():
    assert apply_overrides(named_config("cpu-small"), ["algo.lr=1e-4"]).algo.lr == pytest.approx(1e-4)
    assert env_opts(["drake_object_modulus=1e9", "object_set=single-cube"]) == {
        "drake_object_modulus": 1e9, "object_set": "single-cube"}
