"""What the envs accept at their boundary: actions, the episode contract, scenario and env config values."""

import numpy as np
import pytest

from hacman_drake.config_checks import ConfigError
from hacman_drake.envs import make_env
from hacman_drake.envs.pose_alignment import PoseAlignmentConfig, PoseAlignmentEnv
from hacman_drake.envs.spaces import EpisodeOverError, InvalidActionError, validate_action
from hacman_drake.scenario import load_scenario


def _object_index(obs) -> int:
    return int(np.flatnonzero((obs["object_mask"] > 0.5) & (obs["valid"] > 0.5))[0])


@pytest.mark.parametrize("point", [3.7, 3.0, "3", True, np.bool_(True), np.float32(3.0), [3, 4], None])
def test_point_index_must_be_an_integer(point):
    env = make_env("toy-planar", seed=0)
    obs, _ = env.reset(seed=0)
    with pytest.raises(InvalidActionError, match="integer index"):
        env.step({"point": point, "motion": np.zeros(3, np.float32)})


def test_integer_types_a_policy_produces_are_accepted():
    obs, _ = make_env("toy-planar", seed=0).reset(seed=0)
    i = _object_index(obs)
    for point in (i, np.int64(i), np.int32(i), np.array(i), np.array([i])):
        assert validate_action({"point": point, "motion": [0.1, 0, 0]}, obs)[0] == i


@pytest.mark.parametrize("motion", [np.array([0.5 + 0.5j, 0, 0]), [True, False, True], ["0.1", "0", "0"]])
def test_motion_must_be_real_numbers(motion):
    obs, _ = make_env("toy-planar", seed=0).reset(seed=0)
    with pytest.raises(InvalidActionError, match="real numbers"):
        validate_action({"point": _object_index(obs), "motion": motion}, obs)


@pytest.mark.parametrize("variant", ["toy-planar", "toy-6d"])
def test_toy_action_space_samples_are_always_valid(variant):
    env = make_env(variant, seed=0)
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    for _ in range(200):
        validate_action(env.action_space.sample(), obs)  # raises on the first invalid sample


def test_toy_step_after_truncation_or_close_raises():
    env = make_env("toy-planar", seed=0, max_steps=2)
    obs, _ = env.reset(seed=0)
    a = {"point": _object_index(obs), "motion": np.zeros(3, np.float32)}  # never succeeds or leaves
    assert env.step(a)[3] is False
    assert env.step(a)[3] is True
    with pytest.raises(EpisodeOverError, match="call reset"):
        env.step(a)
    obs, _ = env.reset()
    env.step({"point": _object_index(obs), "motion": np.zeros(3, np.float32)})  # a new episode steps again
    env.close()
    with pytest.raises(EpisodeOverError, match="closed"):
        env.step(a)
    with pytest.raises(EpisodeOverError, match="closed"):
        env.reset()


def test_drake_env_step_after_truncation_or_close_raises():
    env = make_env("single-planar", seed=0, max_steps=1)
    obs, _ = env.reset(seed=0)
    _, _, terminated, truncated, _ = env.step({"point": _object_index(obs), "motion": np.zeros(3, np.float32)})
    assert terminated or truncated
    with pytest.raises(EpisodeOverError):
        env.step({"point": _object_index(obs), "motion": np.zeros(3, np.float32)})
    env.close()
    with pytest.raises(EpisodeOverError, match="closed"):
        env.reset()


class _FailingSimulator:
    """Stands in for a Simulator whose integrator gives up, as Drake's does on a blow-up."""

    def __init__(self, simulator):
        self._simulator = simulator

    def AdvanceTo(self, t):
        raise RuntimeError("Error control wants to select step smaller than minimum allowed (6e-14).")

    def __getattr__(self, name):
        return getattr(self._simulator, name)


def test_drake_simulator_failure_is_a_recorded_failed_step_and_the_env_resets():
    env = make_env("single-planar", seed=0, max_steps=3)
    obs, _ = env.reset(seed=0)
    world = env.unwrapped.backend.world
    real = world.simulator
    world.simulator = _FailingSimulator(real)
    _, reward, terminated, truncated, info = env.step({"point": _object_index(obs), "motion": np.zeros(3, np.float32)})
    assert terminated and not truncated and info["failure"] == "simulation_error" and np.isfinite(reward)
    assert "smaller than minimum allowed" in info["execution_note"]
    world.simulator = real
    obs, _ = env.reset(seed=1)  # the next episode starts cleanly
    _, _, _, _, info = env.step({"point": _object_index(obs), "motion": np.zeros(3, np.float32)})
    assert info["failure"] != "simulation_error"


@pytest.mark.parametrize("yaml_text, key", [
    ("plant_config: {time_step: -0.01}", "plant_config.time_step"),
    ("gripper_gains: {kp_translation: -400.0}", "gripper_gains.kp_translation"),
    ("gripper_gains: {kd_rotation: .nan}", "gripper_gains.kd_rotation"),
    ("bin_bounds: {lower: [0.2, -0.2, 0.0], upper: [-0.2, 0.2, 0.3]}", "bin_bounds.lower"),
    ("bin_bounds: {lower: 0.1}", "bin_bounds.lower"),
    ("gripper_gains: {kp_translation: [1.0, 2.0]}", "gripper_gains.kp_translation"),
    ("gravity: 9.81", "gravity"),
    ("hardware: {max_status_age: 0.0}", "hardware.max_status_age"),
])
def test_scenario_values_are_checked_with_key_and_file(tmp_path, yaml_text, key):
    path = tmp_path / "bad_scenario.yaml"
    path.write_text(yaml_text + "\n")
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    assert key in str(err.value) and str(path) in str(err.value)


def test_negative_time_step_is_an_error_not_a_process_exit(tmp_path):
    path = tmp_path / "scenario.yaml"
    path.write_text("plant_config: {time_step: -0.01}\n")
    with pytest.raises(ConfigError, match="time_step"):  # before: Drake's SystemExit ended the process
        PoseAlignmentEnv(PoseAlignmentConfig(scenario_file=str(path)))


@pytest.mark.parametrize("overrides, key", [
    ({"max_steps": 0}, "max_steps"),
    ({"max_steps": 2.5}, "max_steps"),
    ({"reset_settle": -0.1}, "reset_settle"),
    ({"success_threshold": float("nan")}, "success_threshold"),
    ({"size_scale_range": (1.2, 0.8)}, "size_scale_range"),
    ({"size_scale_range": 1.0}, "size_scale_range"),
    ({"placement_margin": float("inf")}, "placement_margin"),
    ({"perception": {"num_object_points": -1}}, "perception.num_object_points"),
    ({"primitive": {"push_duration": -0.1}}, "primitive.push_duration"),
])
def test_env_config_values_are_checked_with_key(overrides, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        PoseAlignmentConfig(**overrides)


def test_env_config_sections_from_yaml_or_cli_become_dataclasses():
    cfg = PoseAlignmentConfig(perception={"num_object_points": 64}, size_scale_range=[0.8, 1.2])
    assert cfg.perception.num_object_points == 64 and cfg.perception.num_background_points == 400
    assert cfg.size_scale_range == (0.8, 1.2)
