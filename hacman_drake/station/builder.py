"""MakeStation: one function that turns a Scenario into the bin-task diagram.

Modelled on the manipulation course's hardware station: the diagram exports named ports, and the
sim-only ground truth is exported under `cheat.*` names, so nothing downstream can mistake it for
a sensor. A hardware build exports the same non-cheat ports.
"""

from __future__ import annotations

import re
from pathlib import Path

from pydrake.geometry import (
    MakeRenderEngineVtk,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    RenderEngineVtkParams,
    Role,
    RoleAssign,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import Body, ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraConfig, RgbdSensor

from hacman_drake.control.impedance import GripperImpedanceController
from hacman_drake.scenario import Scenario
from hacman_drake.station.camera_scene import add_camera_scene
from hacman_drake.station.cameras import camera_pose
from hacman_drake.station.hardware import MakeHardwareStationInterface
from hacman_drake.station.parking import parking_pose
from hacman_drake.station.parsing import add_models, model_text
from hacman_drake.station.station import Station, StationError  # noqa: F401 (re-exported)

# Scene objects are drawn brown (as in the paper's clutter figure) to tell them from the target.
SCENE_OBJECT_DIFFUSE = "<diffuse>0.45 0.3 0.15 1</diffuse>"


def _add_model(parser: Parser, path: str, what: str) -> ModelInstanceIndex:
    try:
        instances = add_models(parser, path)
    except Exception as err:  # Drake raises RuntimeError with the parse log
        raise StationError(f"cannot load the {what} from {path}: {err}") from err
    if len(instances) != 1:
        raise StationError(f"the {what} file {path} must hold exactly one model, found {len(instances)}")
    return instances[0]


def _single_body(plant: MultibodyPlant, instance: ModelInstanceIndex, path: str) -> Body:
    bodies = plant.GetBodyIndices(instance)
    if len(bodies) != 1:
        raise StationError(f"object model {path} must have exactly one link, found {len(bodies)}")
    return plant.get_body(bodies[0])


def _set_material(plant: MultibodyPlant, scene_graph: SceneGraph, body: Body, scenario: Scenario) -> None:
    """Replace the scenario's overridden contact properties of every collision geometry of `body`:
    its Hunt-Crossley dissipation (s/m) and its hydroelastic modulus (Pa)."""
    overrides = [(group, name, float(value)) for group, name, value in (
        ("material", "hunt_crossley_dissipation", scenario.object_dissipation),
        ("hydroelastic", "hydroelastic_modulus", scenario.object_hydroelastic_modulus)) if value is not None]
    if not overrides:
        return
    inspector = scene_graph.model_inspector()
    for geometry_id in plant.GetCollisionGeometriesForBody(body):
        props = ProximityProperties(inspector.GetProximityProperties(geometry_id))
        for group, name, value in overrides:
            if group == "hydroelastic" and not props.HasProperty(group, name):
                continue  # a rigid-hydroelastic or point-contact geometry has no modulus to replace
            props.UpdateProperty(group, name, value)
        scene_graph.AssignRole(plant.get_source_id(), geometry_id, props, RoleAssign.kReplace)


def _add_scene_objects(plant: MultibodyPlant, scene_graph: SceneGraph, scenario: Scenario) -> list[Body]:
    """The clutter: each scene object file as model `scene{i}::<name>`, parked away from the bin
    (task/clutter.parking_pose) until an episode reset places it."""
    bodies = []
    for i, path in enumerate(scenario.scene_object_sdfs):
        try:
            text = re.sub(r"<diffuse>[^<]*</diffuse>", SCENE_OBJECT_DIFFUSE, model_text(path))
            instances = Parser(plant, f"scene{i}").AddModelsFromString(text, Path(path).suffix.lstrip(".").lower())
        except Exception as err:  # Drake raises RuntimeError with the parse log
            raise StationError(f"cannot load scene object {i} from {path}: {err}") from err
        if len(instances) != 1:
            raise StationError(f"the scene object file {path} must hold exactly one model, found {len(instances)}")
        body = _single_body(plant, instances[0], path)
        _set_material(plant, scene_graph, body, scenario)
        plant.SetDefaultFloatingBaseBodyPose(body, RigidTransform(parking_pose(i)))
        bodies.append(body)
    return bodies


def add_camera(builder: DiagramBuilder, scene_graph: SceneGraph, config: CameraConfig) -> RgbdSensor:
    """An RgbdSensor for `config` (its renderer added to the scene graph on first use)."""
    if not scene_graph.HasRenderer(config.renderer_name):
        scene_graph.AddRenderer(config.renderer_name,
                                MakeRenderEngineVtk(RenderEngineVtkParams(default_clear_color=config.background.rgba[:3])))
    color, depth = config.MakeCameras()
    sensor = RgbdSensor(parent_id=scene_graph.world_frame_id(), X_PB=camera_pose(config),
                        color_camera=color, depth_camera=depth)
    builder.AddNamedSystem(f"{config.name}_sensor", sensor)
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def MakeStation(scenario: Scenario, meshcat: Meshcat | None = None, hardware: bool = False, lcm=None) -> Station:
    """Build the bin-task station. Ports (both builds):

    inputs:  gripper.desired_state (12: x y z roll pitch yaw and their rates)
    outputs: gripper.state (12), {camera}.depth_image (32F, m), {camera}.label_image,
             {camera}.rgb_image, {camera}.X_WC
    sim-only outputs: cheat.body_poses, cheat.query_object, cheat.contact_results

    `scenario.scene_object_sdfs` adds clutter: free bodies labelled by their own body index, so
    label segmentation sees them as background, and colliding with everything, so the
    pre-contact check and the physics treat them as obstacles.
    """
    if hardware:
        return MakeHardwareStationInterface(scenario, lcm)

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    table = _add_model(parser, scenario.table_sdf, "table")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("table_link", table))
    bin_ = _add_model(parser, scenario.bin_sdf, "bin")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("bin_link", bin_))
    gripper = _add_model(parser, scenario.gripper_sdf, "gripper")
    obj = _add_model(parser, scenario.object_sdf, "object")
    object_body = _single_body(plant, obj, scenario.object_sdf)
    _set_material(plant, scene_graph, object_body, scenario)
    scene_bodies = _add_scene_objects(plant, scene_graph, scenario)
    plant.mutable_gravity_field().set_gravity_vector(scenario.gravity)
    plant.Finalize()

    controller = builder.AddNamedSystem(
        "gripper_controller",
        GripperImpedanceController(scenario.gripper_sdf, scenario.gripper_gains, scenario.gravity),
    )
    builder.Connect(plant.get_state_output_port(gripper), controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(gripper))
    builder.ExportInput(controller.GetInputPort("desired_state"), "gripper.desired_state")
    builder.ExportOutput(plant.get_state_output_port(gripper), "gripper.state")

    camera_scene = add_camera_scene(builder, plant, scene_graph) if scenario.cameras else None
    for spec in scenario.cameras:
        sensor = add_camera(builder, camera_scene, spec)
        builder.ExportOutput(sensor.depth_image_32F_output_port(), f"{spec.name}.depth_image")
        builder.ExportOutput(sensor.label_image_output_port(), f"{spec.name}.label_image")
        builder.ExportOutput(sensor.color_image_output_port(), f"{spec.name}.rgb_image")
        builder.ExportOutput(sensor.body_pose_in_world_output_port(), f"{spec.name}.X_WC")

    builder.ExportOutput(plant.get_body_poses_output_port(), "cheat.body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "cheat.query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "cheat.contact_results")

    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
        )

    diagram = builder.Build()
    diagram.set_name("hacman_station")
    return Station(diagram, scenario, plant, scene_graph, object_body, gripper, visualizer, scene_bodies)
