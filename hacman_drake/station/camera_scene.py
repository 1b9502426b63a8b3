"""The cameras' own SceneGraph: a render-only copy of the plant's perception geometry.

A SceneGraph that owns a render engine moves every render geometry in that engine whenever its
poses are updated, and the plant updates them at every 10 ms step for contact: with three
cameras that was 0.03-0.07 ms of a ~0.2 ms physics step, for images taken once per env step.
The cameras render from this second SceneGraph instead. Its frames follow the plant's bodies
through `BodyPosesToFramePoses`, which runs only when an image is evaluated. Each perception
geometry is copied with its shape, its pose on the body and its perception properties (material
and label: MultibodyPlant labels a geometry with its body's index), so the images are the same.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.geometry import FramePoseVector, GeometryFrame, GeometryInstance, PerceptionProperties, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import Context, DiagramBuilder, LeafSystem


class BodyPosesToFramePoses(LeafSystem):
    """Input `body_poses` (the plant's, by body index); output `frame_poses` for the copied frames."""

    def __init__(self, plant: MultibodyPlant, frames: list[tuple[object, int]]):
        super().__init__()
        self._frames = frames  # (FrameId in the camera SceneGraph, body index)
        self._body_poses = self.DeclareAbstractInputPort("body_poses", plant.get_body_poses_output_port().Allocate())
        self.DeclareAbstractOutputPort("frame_poses", lambda: AbstractValue.Make(FramePoseVector()), self._calc)

    def _calc(self, context: Context, output) -> None:
        X_WB = self._body_poses.Eval(context)
        poses = output.get_mutable_value()
        poses.clear()
        for frame_id, body_index in self._frames:
            poses.set_value(frame_id, X_WB[body_index])


def add_camera_scene(builder: DiagramBuilder, plant: MultibodyPlant, plant_scene_graph: SceneGraph) -> SceneGraph:
    """A SceneGraph holding a copy of every perception geometry of the (finalized) plant, posed from its bodies."""
    scene_graph = builder.AddNamedSystem("camera_scene_graph", SceneGraph())
    source_id = scene_graph.RegisterSource("plant_perception_geometry")
    inspector = plant_scene_graph.model_inspector()
    frames = []
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        copies = [(g, inspector.GetPerceptionProperties(g)) for g in plant.GetVisualGeometriesForBody(body)]
        copies = [(g, props) for g, props in copies if props is not None]
        if not copies:
            continue
        frame_id = scene_graph.RegisterFrame(source_id, GeometryFrame(f"body{i}"))
        frames.append((frame_id, i))
        for g, props in copies:
            instance = GeometryInstance(inspector.GetPoseInFrame(g), inspector.GetShape(g).Clone(), inspector.GetName(g))
            copy = scene_graph.RegisterGeometry(source_id, frame_id, instance)
            scene_graph.AssignRole(source_id, copy, PerceptionProperties(props))
    poses = builder.AddNamedSystem("camera_scene_poses", BodyPosesToFramePoses(plant, frames))
    builder.Connect(plant.get_body_poses_output_port(), poses.GetInputPort("body_poses"))
    builder.Connect(poses.GetOutputPort("frame_poses"), scene_graph.get_source_pose_port(source_id))
    return scene_graph
