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


def MakeTaskDiagram(
    scenario: Scenario,
    perception: PerceptionConfig | None = None,
    primitive: PrimitiveConfig | None = None,
    meshcat: Meshcat | None = None,
) -> TaskDiagram:
    """Ports: input `primitive.command`; outputs `observation`, `executor.status`,
    `gripper.state`, and the station's `cheat.*` ports passed through."""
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
    builder.ExportInput(executor.GetInputPort("command"), "primitive.command")
    builder.ExportOutput(observer.GetOutputPort("observation"), "observation")
    builder.ExportOutput(executor.GetOutputPort("status"), "executor.status")
    for name in ("gripper.state", "cheat.body_poses", "cheat.query_object", "cheat.contact_results"):
        builder.ExportOutput(station.diagram.GetOutputPort(name), name)
    diagram = builder.Build()
    diagram.set_name("hacman_task")
    return TaskDiagram(diagram, station, executor, observer)
