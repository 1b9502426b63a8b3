"""The scenario: a typed description of the bin task that one function turns into a station.

Everything the station builder needs is here, as dataclasses that round-trip through YAML with
Drake's typed loader (`yaml_load_typed`), so an experiment is a YAML file, not code.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads real field types.

import dataclasses as dc
import typing
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.sensors import CameraConfig

from hacman_drake import SDF_DIR
from hacman_drake.station.cameras import look_at_camera


def _default_plant_config() -> MultibodyPlantConfig:
    # 10 ms lagged discrete contact. The low-gain gripper (omega_n * dt = 0.2) and the 6 cm
    # hydroelastic cube are stable at it, straight pushes land within ~5 mm of the 5 ms result, and
    # it is ~3x cheaper than 5 ms (scripts/bench_env.py --time-step 0.005 compares). Set 0.005 or
    # 0.002 in a scenario YAML where fidelity matters more than throughput.
    return MultibodyPlantConfig(
        time_step=0.01,
        contact_model="hydroelastic_with_fallback",
        discrete_contact_approximation="lagged",
    )


def _default_cameras() -> list[CameraConfig]:
    # Three 320x240 depth + label cameras around the bin, 120 degrees apart, looking at its centre.
    cams = []
    for i, yaw in enumerate((0.0, 2.0 * np.pi / 3.0, -2.0 * np.pi / 3.0)):
        r = 0.55
        cams.append(look_at_camera(f"camera{i}", eye=[float(r * np.cos(yaw)), float(r * np.sin(yaw)), 0.45],
                                   target=[0.0, 0.0, 0.03]))
    return cams


@dc.dataclass
class GripperGains:
    """Impedance gains of the inverse-dynamics controller, per joint, in acceleration units (1/s^2, 1/s).

    Effective stiffness is mass * kp: with the 0.73 kg hand and kp = 400 that is ~290 N/m, low enough
    that pushes are compliant, as the paper's low-gain operational-space controller.
    """

    kp_translation: float = 400.0
    kd_translation: float = 40.0
    kp_rotation: float = 400.0
    kd_rotation: float = 40.0

    def vectors(self) -> tuple[np.ndarray, np.ndarray]:
        kp = np.array([self.kp_translation] * 3 + [self.kp_rotation] * 3)
        kd = np.array([self.kd_translation] * 3 + [self.kd_rotation] * 3)
        return kp, kd


@dc.dataclass
class BinBounds:
    """Axis-aligned interior of the bin (world frame); the workspace crop and the out-of-bin test use it."""

    lower: list[float] = dc.field(default_factory=lambda: [-0.20, -0.20, 0.0])
    upper: list[float] = dc.field(default_factory=lambda: [0.20, 0.20, 0.30])

    def contains(self, p_W: np.ndarray, margin: float = 0.0) -> bool:
        lo = np.asarray(self.lower) - margin
        hi = np.asarray(self.upper) + margin
        return bool(np.all(p_W >= lo) and np.all(p_W <= hi))


@dc.dataclass
class HardwareConfig:
    """LCM interface of the real setup (used only by the hardware build).

    Cameras publish `drake.lcmt_image_array` (one 32-bit float or 16-bit mm depth image) on
    `{camera_channel_prefix}{camera name}`; the arm's Cartesian impedance controller reads
    `drake.lcmt_panda_command` on `command_channel` and publishes `drake.lcmt_panda_status` on
    `status_channel`, where the six "joints" are the hand pose x y z roll pitch yaw of the
    gripper's virtual chain (see hacman_drake/station/hardware.py).
    """

    lcm_url: str = "udpm://239.255.76.67:7667?ttl=0"
    camera_channel_prefix: str = "DRAKE_RGBD_CAMERA_IMAGES_"
    command_channel: str = "HACMAN_GRIPPER_COMMAND"
    status_channel: str = "HACMAN_GRIPPER_STATUS"
    command_period: float = 0.01
    # Staleness is judged by receive time on the station's clock (and by the sender's stamp when
    # that is older); a stamp more than `max_clock_skew` ahead of the station's clock is rejected,
    # so peers must stamp on the station's clock (e.g. echo the utime of the last command).
    max_image_age: float = 0.5
    max_status_age: float = 0.1
    max_clock_skew: float = 0.05
    # Command limits; a desired state outside any of them is not sent (the last good pose is held).
    # Defaults sit above what the primitive executor commands (a 1 s transit peaks at 1.4 m/s,
    # 6.3 rad/s of yaw and 14 mm / 0.13 rad per 10 ms period); lower them for a slower arm.
    max_linear_speed: float = 2.0  # m/s, norm of the commanded translational velocity
    max_angular_speed: float = 8.0  # rad/s, largest commanded roll/pitch/yaw rate
    max_step_translation: float = 0.03  # m between two consecutive sent commands
    max_step_rotation: float = 0.2  # rad, largest roll/pitch/yaw change between two sent commands
    rpy_lower: list[float] = dc.field(default_factory=lambda: [-0.5, -0.5, -3.2])
    rpy_upper: list[float] = dc.field(default_factory=lambda: [0.5, 0.5, 3.2])


@dc.dataclass
class Scenario:
    """The whole bin task: plant, models, gripper controller, cameras, bin bounds."""

    plant_config: MultibodyPlantConfig = dc.field(default_factory=_default_plant_config)
    table_sdf: str = str(SDF_DIR / "table.sdf")
    bin_sdf: str = str(SDF_DIR / "bin.sdf")
    gripper_sdf: str = str(SDF_DIR / "gripper.sdf")
    object_sdf: str = str(SDF_DIR / "objects" / "cube.sdf")
    # Cluttered bins (paper, Appendix C): other objects in the bin, obstacles without a goal. Each
    # is a free body named `scene{i}::<model>`; their poses are set per episode (task/clutter.py).
    scene_object_sdfs: list[str] = dc.field(default_factory=list)
    gripper_gains: GripperGains = dc.field(default_factory=GripperGains)
    # Hunt-Crossley dissipation (s/m) of the object's collision geometry, replacing its SDF's value
    # (None keeps the SDF's 3 s/m). At the 10 ms lagged step an object landing on an edge is
    # damped far less than the material says: a cube tilted 0.2-0.5 rad still rocks after 1 s
    # (it settles in 0.17-0.27 s at 2 ms), 12 of 70 objects dropped from 0.5 mm creep > 5 mm, and
    # the settle phase often runs its full 0.5 s. 10 s/m at 10 ms settles the tilted cube in
    # 0.13-0.31 s, flat, as 2 ms does, and no object creeps (scripts/bench_rest_drift.py
    # --dissipation sdf|10 compares); pushes land as close to the 2 ms result as with 3 s/m.
    object_dissipation: typing.Optional[float] = 10.0
    # Hydroelastic modulus (Pa) of the object's compliant collision geometry, replacing its SDF's
    # value (None keeps the SDF's 1e7). Under a finger pressing it down, a 1e7 cube's edge sinks
    # 0.6-0.9 mm into the table and springs back when the finger leaves, which carries marginal
    # tilts over the cube's balance point; at 1e9 (hard plastic or wood) it sinks 0.1 mm
    # (hacman_drake/twin/README.md, "Tipping"). 1e9 wants a 2 ms plant step.
    object_hydroelastic_modulus: typing.Optional[float] = None
    # Gripper home: fingertip position (x, y, z) and roll, pitch, yaw; above the cameras' view.
    gripper_home: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.75, 0.0, 0.0, 0.0])
    # Drake's CameraConfig: pose X_PB in the world, size, focal, clipping, depth range, renderer.
    cameras: list[CameraConfig] = dc.field(default_factory=_default_cameras)
    bin_bounds: BinBounds = dc.field(default_factory=BinBounds)
    gravity: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, -9.81])
    hardware: HardwareConfig = dc.field(default_factory=HardwareConfig)


def load_scenario(filename: "str | Path | None" = None, data: "str | None" = None) -> "Scenario":
    """Load a scenario from YAML; keys that are absent keep their defaults. Values are checked
    (config_checks.check_scenario): a bad one raises ConfigError naming the key and the file."""
    from hacman_drake.config_checks import load_checked_scenario

    if filename is None and data is None:
        return Scenario()
    return load_checked_scenario(Scenario, filename, data)


def dump_scenario(scenario: Scenario) -> str:
    return yaml_dump_typed(scenario)
