"""The Meshcat recording frames the bin and shows the goal pose as a translucent ghost."""

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RollPitchYaw

from hacman_drake.scenario import Scenario
from hacman_drake.station.builder import MakeStation
from hacman_drake.viz.meshcat_scene import GHOST_PATH, bin_view, frame_bin, set_goal_ghost, static_html_commands


def _z_up(p_threejs):
    x, y, z = p_threejs  # three.js is y-up: (x, y, z) = (X, Z, -Y) of Drake's z-up world
    return np.array([x, -z, y])


def check_bin_framed(commands, bounds):
    """The page's camera looks at the bin from close enough that the bin fills most of the view."""
    target = [c for c in commands if c.get("type") == "set_target"]
    pos = [c for c in commands if c.get("type") == "set_property" and c["path"] == "/Cameras/default/rotated/<object>"
           and c["property"] == "position"]
    assert target and pos, "the recording keeps Meshcat's default camera"
    p_target, p_eye = _z_up(target[-1]["value"]), _z_up(pos[-1]["value"])
    lo, hi = np.asarray(bounds.lower), np.asarray(bounds.upper)
    assert np.all(p_target >= lo) and np.all(p_target <= hi)
    radius = 0.5 * np.linalg.norm(hi - lo)
    half_angle = np.degrees(np.arcsin(radius / np.linalg.norm(p_eye - p_target)))
    assert 0.6 * 37.5 < half_angle < 37.5  # the bin spans 60-100 % of the 75 degree field of view


def ghosts(commands):
    objs = [c for c in commands if c.get("type") == "set_object" and c["path"].startswith(GHOST_PATH + "/")]
    poses = [c for c in commands if c.get("type") == "set_transform" and c["path"] == GHOST_PATH]
    return objs, poses


def check_ghost(commands, X_WG=None, bounds=None):
    objs, poses = ghosts(commands)
    assert objs, "no goal ghost in the recording"
    for c in objs:
        (mat,) = c["object"]["materials"]
        assert mat["transparent"] and 0.1 < mat["opacity"] < 0.8
    X = np.array(poses[-1]["matrix"]).reshape(4, 4).T  # column-major
    if X_WG is not None:
        np.testing.assert_allclose(X, X_WG, atol=1e-12)
    if bounds is not None:
        assert np.all(X[:3, 3] >= np.asarray(bounds.lower) - 0.01) and np.all(X[:3, 3] <= np.asarray(bounds.upper))
    return X


def test_camera_frames_the_bin_and_the_ghost_sits_at_the_goal():
    scenario = Scenario()
    meshcat = Meshcat()
    station = MakeStation(scenario, meshcat=meshcat)
    X_WG = RigidTransform(RollPitchYaw(0, 0, 0.7), [0.05, -0.08, 0.03]).GetAsMatrix4()
    assert set_goal_ghost(meshcat, station, X_WG) >= 1
    eye, target = frame_bin(meshcat, scenario.bin_bounds)
    np.testing.assert_allclose((eye, target), bin_view(scenario.bin_bounds))
    commands = static_html_commands(meshcat.StaticHtml())
    check_bin_framed(commands, scenario.bin_bounds)
    check_ghost(commands, X_WG=X_WG)
