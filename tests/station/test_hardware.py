"""The hardware build end to end, in-process: fake camera and arm peers on an in-memory LCM."""

import time

import numpy as np
import pytest
from drake import lcmt_panda_command
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from hacman_drake.control.primitive import Phase, PrimitiveConfig
from hacman_drake.policy.scripted import ScriptedPolicy
from hacman_drake.scenario import Scenario
from hacman_drake.station.builder import MakeStation
from hacman_drake.station.lcm_messages import decode_command, encode_depth, encode_status
from hacman_drake.task.diagram import MakeTaskDiagram


def _rendered(task_sim, xyz):
    """Depth images of the cube at `xyz` from the simulated cameras, and its labelled object points."""
    task_sim.reset(xyz=xyz)
    st = task_sim.task.station.diagram
    ctx = st.GetMyContextFromRoot(task_sim.root)
    depth = {c.name: np.array(st.GetOutputPort(f"{c.name}.depth_image").Eval(ctx).data)[..., 0]
             for c in task_sim.task.station.scenario.cameras}
    obs = task_sim.task.diagram.GetOutputPort("observation").Eval(task_sim.root)
    return depth, obs.object_points()


class Peers:
    """A camera peer publishing fixed depth images and an arm peer that tracks commands perfectly."""

    def __init__(self, lcm, scenario, depth):
        self.lcm, self.hw, self.depth = lcm, scenario.hardware, depth
        self.pose = np.r_[scenario.gripper_home, np.zeros(6)]
        self.commands = []
        lcm.Subscribe(self.hw.command_channel, self._on_command)

    def _on_command(self, data):
        x, check = decode_command(lcmt_panda_command.decode(data))
        assert check.ok, check.reason
        self.commands.append(x)
        self.pose = x

    def publish(self, t, image_delay=0.0):
        utime = int(t * 1e6)
        for name, d in self.depth.items():
            self.lcm.Publish(self.hw.camera_channel_prefix + name, encode_depth(d, int((t - image_delay) * 1e6)).encode())
        self.lcm.Publish(self.hw.status_channel, encode_status(self.pose, utime).encode())


def _hardware_loop(scenario, goal_points):
    """The hardware task diagram on an in-memory LCM, goal cloud given, one decision allowed."""
    lcm = DrakeLcm("memq://")
    prim = PrimitiveConfig(precontact_mode="move", transit_duration=1.0)
    task = MakeTaskDiagram(scenario, primitive=prim, policy=ScriptedPolicy(), hardware=True, lcm=lcm)
    sim = Simulator(task.diagram)
    root = sim.get_mutable_context()
    task.diagram.GetInputPort("goal_cloud").FixValue(root, goal_points)
    task.policy.set_budget(task.policy.GetMyMutableContextFromRoot(root), 1)
    return lcm, task, sim, root


def _run(sim, peers, duration, dt=0.02, **publish_kw):
    root = sim.get_mutable_context()
    t_end = root.get_time() + duration
    while root.get_time() < t_end - 1e-9:
        peers.publish(root.get_time(), **publish_kw)
        sim.AdvanceTo(root.get_time() + dt)


def test_one_policy_decision_comes_out_over_lcm(task_sim):
    scenario = Scenario()
    depth, _ = _rendered(task_sim, (0.0, 0.0, 0.03))
    _, goal_points = _rendered(task_sim, (0.08, 0.0, 0.03))
    lcm, task, sim, root = _hardware_loop(scenario, goal_points)
    peers = Peers(lcm, scenario, depth)
    _run(sim, peers, 0.3)
    assert int(task.diagram.GetOutputPort("policy.decisions").Eval(root)[0]) == 1
    ex_ctx = task.executor.GetMyContextFromRoot(root)
    assert task.executor.phase(ex_ctx) == Phase.TRANSIT_IN
    cmd = task.diagram.GetSubsystemByName("policy").GetOutputPort("command").Eval(
        task.policy.GetMyContextFromRoot(root))
    # Goal 8 cm along +x (from registration, no ground truth): push from the -x face along +x.
    assert cmd.contact_W[0] < -0.02 and cmd.motion[0] > 0.5 and cmd.normal_W[0] < -0.7
    _run(sim, peers, 0.8)  # transit: over the pre-contact point at home height, then down to it
    pre = cmd.contact_W + 0.02 * cmd.normal_W
    C = np.array(peers.commands)
    over = (np.linalg.norm(C[:, :2] - pre[:2], axis=1) < 0.01) & (np.abs(C[:, 2] - scenario.gripper_home[2]) < 0.02)
    assert over.any(), "never passed over the pre-contact point at home height"
    assert np.linalg.norm(C[:, :3] - pre, axis=1).min() < 0.005  # reached the pre-contact pose
    assert C[-1, 0] > pre[0] + 0.005  # and then approaches the contact (+x) on its own
    assert len(C) > 40 and np.all(np.isfinite(C))


def test_bad_images_make_no_decision_and_no_motion(task_sim):
    scenario = Scenario()
    depth, goal_points = _rendered(task_sim, (0.0, 0.0, 0.03))
    lcm, task, sim, root = _hardware_loop(scenario, goal_points)
    wrong_size = {k: v[:-1, :-1] for k, v in depth.items()}
    peers = Peers(lcm, scenario, wrong_size)
    _run(sim, peers, 0.2)
    st = task.station.diagram
    st_ctx = st.GetMyContextFromRoot(root)
    assert st.GetOutputPort("camera0.healthy").Eval(st_ctx)[0] == 0.0
    assert "expected 320x240" in st.GetOutputPort("camera0.diagnostics").Eval(st_ctx)
    nan_images = {k: np.full_like(v, np.nan) for k, v in depth.items()}
    peers.depth = nan_images
    _run(sim, peers, 0.2)
    assert "no valid pixel" in st.GetOutputPort("camera1.diagnostics").Eval(st_ctx)
    peers.depth = depth
    _run(sim, peers, 0.2, image_delay=1.0)  # images taken a second ago
    assert "stale" in st.GetOutputPort("camera2.diagnostics").Eval(st_ctx)
    assert int(task.diagram.GetOutputPort("policy.decisions").Eval(root)[0]) == 0
    home = np.asarray(scenario.gripper_home)
    assert all(np.allclose(c[:6], home) for c in peers.commands)


def _station(scenario):
    lcm = DrakeLcm("memq://")
    station = MakeStation(scenario, hardware=True, lcm=lcm)
    sim = Simulator(station.diagram)
    root = sim.get_mutable_context()
    return lcm, station, sim, root, station.diagram.GetMyContextFromRoot(root)


def _ramp(sim, peers, port, start, end, step=0.005):
    """Walk the desired pose from `start` to `end` within the per-period step limit."""
    root = sim.get_mutable_context()
    n = int(np.ceil(np.linalg.norm(np.asarray(end[:3]) - start[:3]) / step)) + 1
    for s in np.linspace(0.0, 1.0, n):
        port.FixValue(root, np.r_[(1 - s) * np.asarray(start[:6]) + s * np.asarray(end[:6]), np.zeros(6)])
        peers.publish(root.get_time())
        sim.AdvanceTo(root.get_time() + 0.01)
    _run(sim, peers, 0.05)


def test_garbage_commands_and_stale_status_hold_the_last_good_pose():
    scenario = Scenario()
    lcm, station, sim, root, st_ctx = _station(scenario)
    port = station.diagram.GetInputPort("gripper.desired_state")
    peers = Peers(lcm, scenario, {})
    good = np.r_[0.05, 0.0, 0.3, 0, 0, 0, np.zeros(6)]
    port.FixValue(root, np.r_[scenario.gripper_home, np.zeros(6)])
    _run(sim, peers, 0.05)
    _ramp(sim, peers, port, np.asarray(scenario.gripper_home), good)
    np.testing.assert_allclose(peers.commands[-1], good)
    for garbage in (np.full(12, np.nan), np.r_[5.0, 0, 0.3, np.zeros(9)]):  # NaN, outside the workspace
        port.FixValue(root, garbage)
        _run(sim, peers, 0.1)
        np.testing.assert_allclose(peers.commands[-1][:6], good[:6])
        assert station.diagram.GetOutputPort("gripper.command_accepted").Eval(st_ctx)[0] == 0.0
    # Arm status goes silent: once it is stale, new commands are held until it is back.
    port.FixValue(root, good)
    sim.AdvanceTo(root.get_time() + 0.3)  # no peer messages: status is now 0.3 s old
    port.FixValue(root, np.r_[0.05, 0.005, 0.3, np.zeros(9)])
    sim.AdvanceTo(root.get_time() + 0.2)
    lcm.HandleSubscriptions(0)
    np.testing.assert_allclose(peers.commands[-1][:6], good[:6])
    assert station.diagram.GetOutputPort("gripper.healthy").Eval(st_ctx)[0] == 0.0


@pytest.mark.parametrize(
    "desired, reason",
    [
        (np.r_[0.05, 0.0, 0.3, 0, 0, 0, 1e6, 0, 0, 0, 0, 0], "linear velocity"),  # a 1e6 m/s twist
        (np.r_[0.05, 0.0, 0.3, 0, 0, 0, 0, 0, 0, 0, 0, 50.0], "angular velocity"),  # 50 rad/s of yaw
        (np.r_[0.05, 0.0, 0.3, 1e4, 0, 0, np.zeros(6)], "roll/pitch/yaw"),  # 1e4 rad of roll
        (np.r_[0.05, 0.0, 0.3, 0, 0, -1e4, np.zeros(6)], "roll/pitch/yaw"),  # -1e4 rad of yaw
        (np.r_[0.05, 0.0, 0.3, 0, 0, 0.5, np.zeros(6)], "rotation step"),  # 0.5 rad of yaw in 10 ms
        (np.r_[0.30, 0.30, 0.0, 0, 0, 0, np.zeros(6)], "position step"),  # from home: 0.86 m in one period
    ],
)
def test_commands_over_a_limit_are_held(desired, reason):
    """Each desired state lies in the workspace; one bound each is broken and must not go out."""
    scenario = Scenario()
    lcm, station, sim, root, st_ctx = _station(scenario)
    port = station.diagram.GetInputPort("gripper.desired_state")
    peers = Peers(lcm, scenario, {})
    home = np.r_[scenario.gripper_home, np.zeros(6)]
    good = home if reason == "position step" else np.r_[0.05, 0.0, 0.3, 0, 0, 0, np.zeros(6)]
    port.FixValue(root, home)
    _run(sim, peers, 0.05)
    _ramp(sim, peers, port, home, good)
    if reason == "position step":
        assert np.linalg.norm(desired[:3] - good[:3]) > 0.85
    n_before = len(peers.commands)
    port.FixValue(root, desired)
    _run(sim, peers, 0.1)
    sent = np.array(peers.commands[n_before:])
    assert len(sent) >= 5
    np.testing.assert_allclose(sent[:, :6], np.tile(good[:6], (len(sent), 1)))  # held at the last good pose
    np.testing.assert_allclose(sent[:, 6:], 0.0)  # with zero twist
    assert station.diagram.GetOutputPort("gripper.command_accepted").Eval(st_ctx)[0] == 0.0
    assert reason in station.diagram.GetOutputPort("gripper.command_diagnostics").Eval(st_ctx)
    nudge = good + np.r_[0.005, 0, 0, np.zeros(9)]  # a good command goes out again
    port.FixValue(root, nudge)
    _run(sim, peers, 0.05)
    np.testing.assert_allclose(peers.commands[-1], nudge)


def _flat_depth(scenario, metres=0.6):
    return {c.name: np.full((c.height, c.width), metres, np.float32) for c in scenario.cameras}


def test_undecodable_packets_are_counted_dropped_and_the_station_keeps_running():
    scenario = Scenario()
    lcm, station, sim, root, st_ctx = _station(scenario)
    hw, cam = scenario.hardware, scenario.cameras[0].name
    port = station.diagram.GetInputPort("gripper.desired_state")
    port.FixValue(root, np.r_[scenario.gripper_home, np.zeros(6)])
    peers = Peers(lcm, scenario, _flat_depth(scenario))
    _run(sim, peers, 0.05)
    out = lambda name: station.diagram.GetOutputPort(name).Eval(st_ctx)  # noqa: E731
    assert out("gripper.healthy")[0] == 1.0 and out(f"{cam}.healthy")[0] == 1.0
    good_status = encode_status(peers.pose, int(root.get_time() * 1e6)).encode()
    bad_status = [
        b"garbage",  # not LCM at all
        good_status[: len(good_status) // 2],  # truncated
        encode_depth(np.ones((4, 4)), int(root.get_time() * 1e6)).encode(),  # wrong type on the channel
    ]
    good_image = encode_depth(peers.depth[cam], int(root.get_time() * 1e6)).encode()
    bad_image = [b"\x00" * 7, good_image[: len(good_image) - 100], good_status]  # garbage, truncated, wrong type
    for status_packet, image_packet in zip(bad_status, bad_image):
        lcm.Publish(hw.status_channel, status_packet)
        lcm.Publish(hw.camera_channel_prefix + cam, image_packet)
        sim.AdvanceTo(root.get_time() + 0.02)  # used to raise ValueError: Decode error, for good
    assert out("gripper.bad_status_messages")[0] == 3 and out(f"{cam}.bad_messages")[0] == 3
    # The next good messages are used: the arm moved 1 cm and the status says so.
    peers.pose = peers.pose + np.r_[0.01, np.zeros(11)]
    t0 = root.get_time()
    _run(sim, peers, 0.05)
    assert root.get_time() >= t0 + 0.05 - 1e-9
    np.testing.assert_allclose(out("gripper.state")[:6], peers.pose[:6])
    assert out("gripper.healthy")[0] == 1.0 and out(f"{cam}.healthy")[0] == 1.0
    assert out("gripper.bad_status_messages")[0] == 3  # good packets are not counted as bad


@pytest.mark.parametrize("stamp", ["future", "wall_clock"])
def test_future_stamped_status_does_not_keep_the_arm_healthy(stamp):
    scenario = Scenario()
    lcm, station, sim, root, st_ctx = _station(scenario)
    hw = scenario.hardware
    port = station.diagram.GetInputPort("gripper.desired_state")
    home = np.r_[scenario.gripper_home, np.zeros(6)]
    port.FixValue(root, home)
    peers = Peers(lcm, scenario, {})
    _run(sim, peers, 0.05)
    healthy = lambda: station.diagram.GetOutputPort("gripper.healthy").Eval(st_ctx)[0]  # noqa: E731
    assert healthy() == 1.0
    utime = int((root.get_time() + 1000.0) * 1e6) if stamp == "future" else int(time.time() * 1e6)
    lcm.Publish(hw.status_channel, encode_status(peers.pose, utime).encode())
    sim.AdvanceTo(root.get_time() + 0.05)
    assert healthy() == 0.0  # rejected at once, not trusted as fresh
    n_before = len(peers.commands)
    port.FixValue(root, home + np.r_[0.0, 0.005, -0.005, np.zeros(9)])
    sim.AdvanceTo(root.get_time() + 5.0)  # 5 s of silence
    lcm.HandleSubscriptions(0)
    assert healthy() == 0.0
    np.testing.assert_allclose(np.array(peers.commands[n_before:])[:, :6], np.tile(home[:6], (len(peers.commands) - n_before, 1)))


def test_images_are_judged_by_receive_time_and_future_stamps_rejected():
    scenario = Scenario()
    lcm, station, sim, root, st_ctx = _station(scenario)
    station.diagram.GetInputPort("gripper.desired_state").FixValue(root, np.r_[scenario.gripper_home, np.zeros(6)])
    cam = scenario.cameras[0].name
    peers = Peers(lcm, scenario, _flat_depth(scenario))
    out = lambda name: station.diagram.GetOutputPort(name).Eval(st_ctx)  # noqa: E731
    _run(sim, peers, 0.05, image_delay=-1000.0)  # images stamped 1000 s ahead
    assert out(f"{cam}.healthy")[0] == 0.0 and "future" in out(f"{cam}.diagnostics")
    assert np.isnan(np.asarray(out(f"{cam}.depth_image").data)).all()
    _run(sim, peers, 0.05)  # properly stamped images are used
    assert out(f"{cam}.healthy")[0] == 1.0
    sim.AdvanceTo(root.get_time() + 1.0)  # camera silent for 1 s (> max_image_age)
    assert out(f"{cam}.healthy")[0] == 0.0 and "stale" in out(f"{cam}.diagnostics")


@pytest.mark.parametrize("key, value", [("max_linear_speed", 0.0), ("max_step_rotation", float("nan")),
                                        ("rpy_lower", [0.0, 0.0, 4.0]), ("max_clock_skew", -1.0)])
def test_limits_that_would_disable_a_check_are_refused(key, value):
    import dataclasses as dc

    scenario = Scenario()
    scenario.hardware = dc.replace(scenario.hardware, **{key: value})
    with pytest.raises(ValueError, match=f"hardware.{key}"):
        MakeStation(scenario, hardware=True, lcm=DrakeLcm("memq://"))
