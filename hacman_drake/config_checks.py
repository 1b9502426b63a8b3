"""Value checks for the scenario and the env config, with messages that name the key and its source.

Drake's typed loader checks the YAML's shape but not its values: a negative `time_step` reaches the
plant and ends the process through Drake's SystemExit, inverted bin bounds or a NaN threshold give
an env that runs and means nothing. These checks run where the configs are made (load_scenario,
PoseAlignmentConfig.__post_init__), kept apart from the dataclasses so each stays a plain schema.
"""

from __future__ import annotations

import dataclasses as dc
import math
import typing
from numbers import Integral, Real
from typing import Any


class ConfigError(ValueError):
    """A config value that cannot be used; the message names the source and the dotted key."""


def command_line_value(raw: str) -> Any:
    """A `KEY=VALUE` value from the command line, read as YAML (5, true, [0.8, 1.2]). YAML 1.1 reads
    `1e-4` and `1e9` (no dot) as strings; they are taken as the numbers the user typed."""
    import yaml

    value = yaml.safe_load(raw)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    return value


def _where(source: str | None) -> str:
    return f"{source}: " if source else ""


def _is_number(v: Any) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool)


def check_yaml_shape(data: Any, schema: type, source: str | None, prefix: str = "") -> None:
    """Lists where the schema has lists, mappings where it has sections, scalars where it has numbers,
    before Drake's loader turns a mismatch into "'float' object is not iterable"."""
    if not isinstance(data, dict) or not dc.is_dataclass(schema):
        return
    hints = typing.get_type_hints(schema)
    for key, value in data.items():
        if key not in hints:
            continue  # unknown keys: Drake's loader names them itself
        name, hint = prefix + key, hints[key]
        origin = typing.get_origin(hint)
        if dc.is_dataclass(hint):
            if not isinstance(value, dict):
                raise ConfigError(f"{_where(source)}{name} must be a mapping of {hint.__name__} fields, got {value!r}")
            check_yaml_shape(value, hint, source, name + ".")
        elif origin in (list, tuple):
            if not isinstance(value, list):
                raise ConfigError(f"{_where(source)}{name} must be a list, got {value!r}")
            (item,) = typing.get_args(hint)[:1] or (None,)
            if item is not None and dc.is_dataclass(item):
                for i, v in enumerate(value):
                    if not isinstance(v, dict):
                        raise ConfigError(f"{_where(source)}{name}[{i}] must be a mapping, got {v!r}")
                    check_yaml_shape(v, item, source, f"{name}[{i}].")
        elif hint in (float, int) and isinstance(value, (list, dict)):
            raise ConfigError(f"{_where(source)}{name} must be a single number, got {value!r}")


def _finite(source, key, v, low: float | None = None, strict: bool = False, integer: bool = False) -> None:
    kind = "an integer" if integer else "a number"
    if integer and (isinstance(v, bool) or not isinstance(v, Integral)):
        raise ConfigError(f"{_where(source)}{key} must be {kind}, got {v!r}")
    if not _is_number(v) or not math.isfinite(v):
        raise ConfigError(f"{_where(source)}{key} must be a finite number, got {v!r}")
    if low is not None and (v <= low if strict else v < low):
        raise ConfigError(f"{_where(source)}{key} must be {'>' if strict else '>='} {low:g}, got {v!r}")


def _vector(source, key, v, n: int) -> list[float]:
    if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) != n:
        raise ConfigError(f"{_where(source)}{key} must be a list of {n} numbers, got {v!r}")
    for i, x in enumerate(v):
        _finite(source, f"{key}[{i}]", x)
    return [float(x) for x in v]


def _drake_tag_loader():
    """A safe YAML loader that reads Drake's type tags (`!FovDegrees`, `!Rpy`, as CameraConfig
    writes them) as the plain mapping, list or scalar they tag: the shape check needs no types."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def untagged(loader, _suffix, node):
        if isinstance(node, yaml.MappingNode):
            return loader.construct_mapping(node, deep=True)
        if isinstance(node, yaml.SequenceNode):
            return loader.construct_sequence(node, deep=True)
        return loader.construct_scalar(node)

    Loader.add_multi_constructor("!", untagged)
    return Loader


_DrakeTagLoader = _drake_tag_loader()


def load_checked_scenario(schema: type, filename: Any = None, data: str | None = None) -> Any:
    """Drake's typed load of a scenario YAML (file or string), its shape and values checked."""
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    source = str(filename) if filename is not None else "scenario data"
    try:
        text = open(filename).read() if filename is not None else data
        raw = yaml.load(text, Loader=_DrakeTagLoader)
    except (OSError, yaml.YAMLError) as err:
        raise ConfigError(f"{source}: cannot read the scenario: {err}") from err
    check_yaml_shape(raw, schema, source)
    try:
        scenario = yaml_load_typed(schema=schema, data=text, defaults=schema())
    except (RuntimeError, TypeError, ValueError) as err:
        raise ConfigError(f"{source}: {err}") from err
    return check_scenario(scenario, source)


def check_scenario(scenario: Any, source: str | None = None) -> Any:
    """Raise ConfigError for a scenario value the station cannot be built with or would misread."""
    s, src = scenario, source or "scenario"
    pc = s.plant_config
    _finite(src, "plant_config.time_step", pc.time_step, 0.0)
    for key in ("penetration_allowance", "stiction_tolerance"):
        if hasattr(pc, key):
            _finite(src, f"plant_config.{key}", getattr(pc, key), 0.0, strict=True)
    for f in dc.fields(s.gripper_gains):
        _finite(src, f"gripper_gains.{f.name}", getattr(s.gripper_gains, f.name), 0.0)
    if getattr(s, "object_dissipation", None) is not None:
        _finite(src, "object_dissipation", s.object_dissipation, 0.0)
    if getattr(s, "object_hydroelastic_modulus", None) is not None:
        _finite(src, "object_hydroelastic_modulus", s.object_hydroelastic_modulus, 0.0, strict=True)
    _vector(src, "gripper_home", s.gripper_home, 6)
    _vector(src, "gravity", s.gravity, 3)
    lo = _vector(src, "bin_bounds.lower", s.bin_bounds.lower, 3)
    hi = _vector(src, "bin_bounds.upper", s.bin_bounds.upper, 3)
    for i, axis in enumerate("xyz"):
        if not lo[i] < hi[i]:
            raise ConfigError(f"{src}: bin_bounds.lower must be below bin_bounds.upper on every axis; "
                              f"{axis}: {lo[i]} >= {hi[i]}")
    for i, cam in enumerate(s.cameras):
        key = f"cameras[{i}]"
        for dim in ("width", "height"):
            if hasattr(cam, dim):
                _finite(src, f"{key}.{dim}", getattr(cam, dim), 1, integer=True)
        if hasattr(cam, "fov_y_deg"):
            _finite(src, f"{key}.fov_y_deg", cam.fov_y_deg, 0.0, strict=True)
            if cam.fov_y_deg >= 180:
                raise ConfigError(f"{src}: {key}.fov_y_deg must be below 180, got {cam.fov_y_deg}")
        if hasattr(cam, "z_near") and hasattr(cam, "z_far"):
            _finite(src, f"{key}.z_near", cam.z_near, 0.0, strict=True)
            _finite(src, f"{key}.z_far", cam.z_far, cam.z_near, strict=True)
    hw = s.hardware
    for key in ("command_period", "max_image_age", "max_status_age"):
        _finite(src, f"hardware.{key}", getattr(hw, key), 0.0, strict=True)
    return scenario


# Env-config keys that must be strictly positive; every other number must be finite and >= 0.
_ENV_POSITIVE = {"success_threshold", "perception.object_voxel", "perception.background_voxel",
                 "perception.normal_radius", "perception.max_depth", "registration.voxel",
                 "primitive.update_period"}
_ENV_AT_LEAST_ONE = {"max_steps", "size_scale_bins", "perception.background_pixel_stride",
                     "perception.normal_max_nn", "primitive.action_repeat", "registration.ransac_iterations"}


def _check_numbers(obj: Any, source: str, prefix: str) -> None:
    hints = typing.get_type_hints(type(obj))
    for f in dc.fields(obj):
        key, v, hint = prefix + f.name, getattr(obj, f.name), hints.get(f.name)
        if dc.is_dataclass(v):
            _check_numbers(v, source, key + ".")
        elif hint is bool:
            if not isinstance(v, bool):
                raise ConfigError(f"{source}: {key} must be true or false, got {v!r}")
        elif hint in (int, float):
            integer = hint is int
            if key in _ENV_AT_LEAST_ONE:
                _finite(source, key, v, 1, integer=integer)
            else:
                _finite(source, key, v, 0.0, strict=key in _ENV_POSITIVE, integer=integer)


def check_env_config(cfg: Any, source: str = "env config") -> None:
    """PoseAlignmentConfig values: counts >= 1, finite non-negative sizes, ordered ranges."""
    for f in dc.fields(cfg):  # nested sections given as mappings (YAML, --env-opt) become their dataclass
        v = getattr(cfg, f.name)
        default = f.default_factory() if f.default_factory is not dc.MISSING else None
        if isinstance(v, dict) and dc.is_dataclass(default):
            try:
                setattr(cfg, f.name, dc.replace(default, **v))
            except TypeError as err:
                raise ConfigError(f"{source}: {f.name}: {err}") from err
    _check_numbers(cfg, source, "")
    r = cfg.size_scale_range
    lo, hi = _vector(source, "size_scale_range", r, 2)
    if not 0 < lo <= hi:
        raise ConfigError(f"{source}: size_scale_range must be (low, high) with 0 < low <= high, got {list(r)}")
    cfg.size_scale_range = (lo, hi)
    if cfg.drake_time_step is not None:
        _finite(source, "drake_time_step", cfg.drake_time_step, 0.0, strict=True)
    if cfg.drake_object_modulus is not None:
        _finite(source, "drake_object_modulus", cfg.drake_object_modulus, 0.0, strict=True)
