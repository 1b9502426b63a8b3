"""What `MakeStation` returns, in a module of its own so both builds (sim and hardware) import it."""

from __future__ import annotations

import dataclasses as dc

from pydrake.geometry import MeshcatVisualizer, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Body, ModelInstanceIndex
from pydrake.systems.framework import Diagram

from hacman_drake.scenario import Scenario


class StationError(RuntimeError):
    """The scenario cannot be built into a station (missing file, malformed model)."""


@dc.dataclass
class Station:
    """The built diagram plus handles a simulation user needs (plant, bodies); hardware builds have no plant."""

    diagram: Diagram
    scenario: Scenario
    plant: MultibodyPlant | None = None
    scene_graph: SceneGraph | None = None
    object_body: Body | None = None
    gripper: ModelInstanceIndex | None = None
    meshcat_visualizer: MeshcatVisualizer | None = None
    scene_object_bodies: list[Body] = dc.field(default_factory=list)  # clutter (scenario.scene_object_sdfs)
