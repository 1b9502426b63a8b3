import numpy as np
from pydrake.common.yaml import yaml_load_typed

from hacman_drake.scenario import Scenario, dump_scenario, load_scenario
from hacman_drake.station.builder import MakeStation, StationError


def test_station_exports_named_ports():
    station = MakeStation(Scenario())
    d = station.diagram
    inputs = {d.get_input_port(i).get_name() for i in range(d.num_input_ports())}
    outputs = {d.get_output_port(i).get_name() for i in range(d.num_output_ports())}
    assert inputs == {"gripper.desired_state"}
    for cam in ("camera0", "camera1", "camera2"):
        for port in ("depth_image", "label_image", "rgb_image", "X_WC"):
            assert f"{cam}.{port}" in outputs
    assert {"gripper.state", "cheat.body_poses", "cheat.query_object"} <= outputs
    # gripper: 6 chain joints; object: a free body (7 q, 6 v)
    assert station.plant.num_positions() == 13 and station.plant.num_velocities() == 12
    assert station.plant.num_actuators() == 6


def test_scenario_round_trips_through_yaml(tmp_path):
    scenario = Scenario()
    scenario.gripper_gains.kp_translation = 123.0
    scenario.plant_config.time_step = 0.002
    path = tmp_path / "scenario.yaml"
    path.write_text(dump_scenario(scenario))
    loaded = load_scenario(path)
    assert loaded.gripper_gains.kp_translation == 123.0
    assert loaded.plant_config.time_step == 0.002
    assert loaded.plant_config.contact_model == "hydroelastic_with_fallback"
    assert [c.name for c in loaded.cameras] == ["camera0", "camera1", "camera2"]
    partial = load_scenario(data="gripper_gains: {kp_translation: 50.0}")
    assert partial.gripper_gains.kp_translation == 50.0 and len(partial.cameras) == 3


def test_cameras_are_drake_camera_configs_loaded_from_yaml():
    from pydrake.systems.sensors import CameraConfig

    from hacman_drake.station.cameras import camera_pose, intrinsics

    scenario = load_scenario(data="""
cameras:
- name: top
  width: 160
  height: 120
  focal: !FocalLength {x: 150.0, y: 140.0}
  center_x: 80.0
  X_PB:
    translation: [0.0, 0.0, 0.8]
    rotation: !Rpy {deg: [180.0, 0.0, 0.0]}
""")
    (cam,) = scenario.cameras
    assert isinstance(cam, CameraConfig) and cam.name == "top"
    np.testing.assert_array_equal(intrinsics(cam), [[150.0, 0.0, 80.0], [0.0, 140.0, 59.5], [0.0, 0.0, 1.0]])
    station = MakeStation(scenario)  # the sensor sits where the config says, and renders its size
    ctx = station.diagram.CreateDefaultContext()
    X = station.diagram.GetOutputPort("top.X_WC").Eval(ctx)
    np.testing.assert_allclose(X.GetAsMatrix4(), camera_pose(cam).GetAsMatrix4(), atol=1e-15)
    np.testing.assert_allclose(X.rotation().col(2), [0.0, 0.0, -1.0], atol=1e-12)  # looking down
    station.diagram.GetInputPort("gripper.desired_state").FixValue(ctx, np.r_[scenario.gripper_home, np.zeros(6)])
    assert np.asarray(station.diagram.GetOutputPort("top.depth_image").Eval(ctx).data).shape == (120, 160, 1)


def test_default_cameras_keep_the_pinhole_of_a_45_degree_vertical_fov():
    from hacman_drake.station.cameras import intrinsics

    for cam in Scenario().cameras:  # what the observer's back-projection and the twin's rays use
        f = 120.0 / np.tan(np.radians(22.5))
        np.testing.assert_allclose(intrinsics(cam), [[f, 0.0, 159.5], [0.0, f, 119.5], [0.0, 0.0, 1.0]], rtol=1e-15)


def test_missing_object_file_is_a_clear_error(tmp_path):
    scenario = Scenario(object_sdf=str(tmp_path / "nope.sdf"))
    try:
        MakeStation(scenario)
    except StationError as err:
        assert "object" in str(err) and "nope.sdf" in str(err)
    else:
        raise AssertionError("expected StationError")


def test_object_at_rest_stays_at_rest(task_sim):
    task_sim.reset(settle=0.1)
    X0 = task_sim.object_pose()
    task_sim.simulator.AdvanceTo(task_sim.root.get_time() + 1.0)
    X1 = task_sim.object_pose()
    assert np.linalg.norm(X1.translation() - X0.translation()) < 1e-3
    angle = X0.rotation().inverse().multiply(X1.rotation()).ToAngleAxis().angle()
    assert np.degrees(angle) < 0.5
    assert abs(X1.translation()[2] - 0.03) < 2e-3  # resting on the table, hydroelastic squish < 2 mm


def test_models_parsed_from_text_match_the_file_parse():
    """The builder parses model files as text (25x faster); meshes, masses and contact properties are the same."""
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from hacman_drake.objects.dataset import load_object_set
    from hacman_drake.station.parsing import add_models

    path = str(load_object_set("all")[0].sdf_path)  # a mesh object with relative URIs
    summaries = []
    for parse in (lambda p: p.AddModels(path), lambda p: add_models(p, path)):
        plant, scene_graph = MultibodyPlant(0.01), SceneGraph()
        plant.RegisterAsSourceForSceneGraph(scene_graph)
        (instance,) = parse(Parser(plant))
        plant.Finalize()
        body = plant.get_body(plant.GetBodyIndices(instance)[0])
        inspector = scene_graph.model_inspector()
        geoms = plant.GetCollisionGeometriesForBody(body) + plant.GetVisualGeometriesForBody(body)
        summaries.append((body.default_mass(), [str(inspector.GetShape(g).source().path()) for g in geoms],
                          [str(inspector.GetProximityProperties(g)) for g in plant.GetCollisionGeometriesForBody(body)]))
    assert summaries[0] == summaries[1] and len(summaries[0][1]) > 1


def _drop_tilted_cube(scenario: Scenario, tilt: float, seconds: float = 1.0) -> tuple[float, np.ndarray]:
    """A cube released at rest on one edge, tilted by `tilt` (rad): when it is last seen moving, its rest pose."""
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.systems.analysis import Simulator

    station = MakeStation(scenario)
    sim = Simulator(station.diagram)
    ctx = sim.get_mutable_context()
    plant, body = station.plant, station.object_body
    pc = plant.GetMyMutableContextFromRoot(ctx)
    station.diagram.GetInputPort("gripper.desired_state").FixValue(ctx, np.r_[scenario.gripper_home, np.zeros(6)])
    plant.SetPositions(pc, station.gripper, scenario.gripper_home)
    h = 0.03 * (np.cos(tilt) + np.sin(tilt)) + 5e-4
    plant.SetFreeBodyPose(pc, body, RigidTransform(RollPitchYaw(0.0, tilt, 0.3), [0.0, 0.0, h]))
    sim.Initialize()
    last_moving = 0.0
    for k in range(1, int(round(seconds / 0.01)) + 1):
        sim.AdvanceTo(0.01 * k)
        V = plant.EvalBodySpatialVelocityInWorld(pc, body)
        if np.linalg.norm(V.translational()) >= 0.01 or np.linalg.norm(V.rotational()) >= 0.1:  # the settle thresholds
            last_moving = 0.01 * k
    return last_moving, plant.EvalBodyPoseInWorld(pc, body).GetAsMatrix4()


def test_a_cube_dropped_on_an_edge_settles_flat_at_the_station_step():
    """At the 10 ms step the object's dissipation must damp an edge landing (with the SDF's 3 s/m
    the cube still rocks after 1 s, 3 mm off the table); 2 ms settles in 0.17-0.27 s."""
    for tilt in (0.2, 0.5):
        last_moving, X = _drop_tilted_cube(Scenario(), tilt)
        assert last_moving < 0.5, (tilt, last_moving)
        assert abs(X[2, 3] - 0.03) < 5e-4 and X[2, 2] > np.cos(np.radians(1.0)), (tilt, X[:3, 3], X[2, 2])


def test_cameras_render_a_copy_of_the_plant_geometry_that_follows_the_bodies():
    """The cameras' SceneGraph (no render engine in the physics one) holds the plant's perception
    geometry with its labels, and its frames follow the plant's bodies when an image is taken."""
    from pydrake.geometry import Role
    from pydrake.math import RigidTransform

    station = MakeStation(Scenario())
    d = station.diagram
    plant_sg, camera_sg = station.scene_graph, d.GetSubsystemByName("camera_scene_graph")
    assert plant_sg.RendererCount() == 0 and camera_sg.RendererCount() == 1
    names = lambda sg: sorted(sg.model_inspector().GetName(g) for g in sg.model_inspector().GetAllGeometryIds(Role.kPerception))
    assert names(plant_sg) == names(camera_sg) and len(names(camera_sg)) == 8  # table, 4 walls, fingers, palm, cube
    ctx = d.CreateDefaultContext()
    d.GetInputPort("gripper.desired_state").FixValue(ctx, np.r_[station.scenario.gripper_home, np.zeros(6)])
    plant_ctx = station.plant.GetMyMutableContextFromRoot(ctx)
    label = int(station.object_body.index())
    centroids = []
    for x in (0.0, 0.08):
        station.plant.SetFreeBodyPose(plant_ctx, station.object_body, RigidTransform([x, 0.0, 0.03]))
        image = np.asarray(d.GetOutputPort("camera1.label_image").Eval(ctx).data)[..., 0]
        v, u = np.nonzero(image == label)
        assert len(u) > 300
        centroids.append(np.array([u.mean(), v.mean()]))
    assert np.linalg.norm(centroids[1] - centroids[0]) > 10.0  # pixels: the copy moved with the body


def _object_material(station, group: str, name: str) -> list[float]:
    inspector = station.scene_graph.model_inspector()
    return [inspector.GetProximityProperties(g).GetProperty(group, name)
            for g in station.plant.GetCollisionGeometriesForBody(station.object_body)]


def test_scenario_overrides_the_objects_modulus_and_dissipation():
    default = MakeStation(Scenario())
    assert _object_material(default, "hydroelastic", "hydroelastic_modulus") == [1e7]  # the cube SDF's
    hard = MakeStation(Scenario(object_hydroelastic_modulus=1e9, object_dissipation=4.0))
    assert _object_material(hard, "hydroelastic", "hydroelastic_modulus") == [1e9]
    assert _object_material(hard, "material", "hunt_crossley_dissipation") == [4.0]


def test_a_non_positive_modulus_is_a_config_error():
    import pytest

    from hacman_drake.config_checks import ConfigError

    with pytest.raises(ConfigError, match="object_hydroelastic_modulus"):
        load_scenario(data="object_hydroelastic_modulus: 0.0\n")
