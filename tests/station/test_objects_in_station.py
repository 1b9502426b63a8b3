"""Every object the object pipeline ships loads into the station, renders and is observed."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hacman_drake.envs.episodes import place
from hacman_drake.objects.dataset import load_object_set
from hacman_drake.scenario import Scenario
from hacman_drake.station.sim_driver import set_gripper
from hacman_drake.station.task import MakeTaskDiagram
from pydrake.math import RigidTransform

ALL = load_object_set("all")


def _observe(spec):
    task = MakeTaskDiagram(dc.replace(Scenario(), object_sdf=str(spec.sdf_path)))
    sim = Simulator(task.diagram)
    root = sim.get_mutable_context()
    st = task.station
    pc = st.plant.GetMyMutableContextFromRoot(root)
    X = place(np.asarray(spec.stable_poses[0]), np.zeros(2), 0.0)
    st.plant.SetFreeBodyPose(pc, st.object_body, RigidTransform(X))
    set_gripper(task, root, np.asarray(task.station.scenario.gripper_home))
    task.diagram.GetInputPort("primitive.command").FixValue(root, None)
    sim.AdvanceTo(0.5)
    X1 = st.plant.GetFreeBodyPose(pc, st.object_body)
    obs = task.diagram.GetOutputPort("observation").Eval(root)
    return X, X1.GetAsMatrix4(), obs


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
