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
