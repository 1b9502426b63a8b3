"""The task diagram: station + point-cloud observer + primitive executor, wired once.

The env, `hacman-drake run` and the demo all drive this same diagram; the policy (or a script)
only feeds `primitive.command` and reads `observation`.
"""

from __future__ import annotations

import dataclasses as dc

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder

from hacman_drake.control.primitive import PrimitiveConfig, PrimitiveExecutor
from hacman_drake.perception.observer import PointCloudObserver
from hacman_drake.perception.point_cloud import PerceptionConfig
from hacman_drake.scenario import Scenario
from hacman_drake.station.builder import MakeStation, Station


@dc.dataclass
class TaskDiagram:
    diagram: Diagram
    station: Station
    executor: PrimitiveExecutor
    observer: PointCloudObserver
    policy: object | None = None  # HACManPolicy when the diagram closes the loop
    goal_flow: object | None = None


def MakeTaskDiagram(
    scenario: Scenario,
    perception: PerceptionConfig | None = None,
    primitive: PrimitiveConfig | None = None,
    meshcat: Meshcat | None = None,
    policy=None,
    policy_period: float = 0.01,
) -> TaskDiagram:
    """Ports: input `primitive.command`; outputs `observation`, `executor.status`,
    `gripper.state`, and the station's `cheat.*` ports passed through.

    With `policy` (an object with `decide(obs)`), the loop is closed inside the diagram:
    observer -> GoalFlow (ground truth) -> HACManPolicy -> executor. Then the input is `goal_pose`
    (RigidTransform) instead of `primitive.command`, and `critic_map`, `goal_distance`,
    `policy.decisions` are exported too.
    """
    perception = perception or PerceptionConfig()
    primitive = primitive or PrimitiveConfig()
    builder = DiagramBuilder()
    station = MakeStation(scenario, meshcat=meshcat)
    builder.AddNamedSystem("station", station.diagram)
    labels = {int(station.object_body.index())}
    observer = builder.AddNamedSystem(
        "observer", PointCloudObserver(scenario.cameras, scenario.bin_bounds, perception, object_labels=labels)
    )
    for cam in scenario.cameras:
        for port in ("depth_image", "label_image", "X_WC"):
            name = f"{cam.name}.{port}"
            builder.Connect(station.diagram.GetOutputPort(name), observer.GetInputPort(name))
    executor = builder.AddNamedSystem("executor", PrimitiveExecutor(primitive, scenario.gripper_home))
    builder.Connect(executor.GetOutputPort("desired_state"), station.diagram.GetInputPort("gripper.desired_state"))
    policy_system = goal_flow = None
    if policy is None:
        builder.ExportInput(executor.GetInputPort("command"), "primitive.command")
    else:
        from hacman_drake.perception.goal_flow_system import GoalFlow
        from hacman_drake.policy.system import HACManPolicy

        goal_flow = builder.AddNamedSystem("goal_flow", GoalFlow("ground_truth", int(station.object_body.index())))
        builder.Connect(observer.GetOutputPort("observation"), goal_flow.GetInputPort("observation"))
        builder.Connect(station.diagram.GetOutputPort("cheat.body_poses"), goal_flow.GetInputPort("body_poses"))
        builder.ExportInput(goal_flow.GetInputPort("goal_pose"), "goal_pose")
        policy_system = builder.AddNamedSystem("policy", HACManPolicy(policy, period=policy_period, budget=0))
        builder.Connect(goal_flow.GetOutputPort("observation"), policy_system.GetInputPort("observation"))
        builder.Connect(executor.GetOutputPort("status"), policy_system.GetInputPort("executor.status"))
        builder.Connect(policy_system.GetOutputPort("command"), executor.GetInputPort("command"))
        builder.ExportOutput(policy_system.GetOutputPort("critic_map"), "critic_map")
        builder.ExportOutput(policy_system.GetOutputPort("decisions"), "policy.decisions")
        builder.ExportOutput(goal_flow.GetOutputPort("goal_distance"), "goal_distance")
        builder.ExportOutput(goal_flow.GetOutputPort("observation"), "observation_with_flow")
    builder.ExportOutput(observer.GetOutputPort("observation"), "observation")
    builder.ExportOutput(executor.GetOutputPort("status"), "executor.status")
    for name in ("gripper.state", "cheat.body_poses", "cheat.query_object", "cheat.contact_results"):
        builder.ExportOutput(station.diagram.GetOutputPort(name), name)
    diagram = builder.Build()
    diagram.set_name("hacman_task")
    return TaskDiagram(diagram, station, executor, observer, policy_system, goal_flow)
