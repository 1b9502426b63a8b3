"""Every object the object pipeline ships loads into the station, renders and is observed."""

import dataclasses as dc

import numpy as np
import pytest

from hacman_drake.objects.dataset import load_object_set
from hacman_drake.scenario import Scenario
from hacman_drake.task.diagram import MakeTaskDiagram
from hacman_drake.task.drake_world import DrakeTaskWorld
from hacman_drake.task.episodes import place
from hacman_drake.task.world import reset_episode

ALL = load_object_set("all")


def _observe(spec):
    task = MakeTaskDiagram(dc.replace(Scenario(), object_sdf=str(spec.sdf_path)))
    world = DrakeTaskWorld(task)
    X = place(np.asarray(spec.stable_poses[0]), np.zeros(2), 0.0)
    reset_episode(world, X, 0, task.station.scenario.gripper_home, 0.5)
    return X, world.object_pose(), world.observe().as_dict()


def _check(spec):
    X0, X1, obs = _observe(spec)
    assert np.linalg.norm(X1[:3, 3] - X0[:3, 3]) < 0.01, f"{spec.name} moved from its stable pose"
    obj = (obs["object_mask"] > 0.5) & (obs["valid"] > 0.5)
    assert obj.sum() >= 50, f"{spec.name}: only {obj.sum()} object points observed"
    extent = np.ptp(obs["points"][obj], axis=0)
    assert np.max(extent) > 0.5 * np.max(spec.extent_m), f"{spec.name}: observed extent {extent}"


@pytest.mark.parametrize("spec", ALL[:4], ids=lambda s: s.name)
def test_objects_load_render_and_rest(spec):
    _check(spec)


@pytest.mark.slow
@pytest.mark.parametrize("spec", ALL[4:], ids=lambda s: s.name)
def test_all_objects_load_render_and_rest(spec):
    _check(spec)
