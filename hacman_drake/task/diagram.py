"""The task diagram: station + point-cloud observer + primitive executor (+ goal flow + policy), wired once.

It sits beside the station, as the manipulation course's `AddPointClouds` sits beside
`MakeHardwareStation`: the station knows nothing of perception or policies. The env,
`hacman-drake run` and the demo all drive this same diagram; the policy (or a script) only
feeds `primitive.command` and reads `observation`.
"""

from __future__ import annotations

import dataclasses as dc

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder, InputPort, OutputPort

from hacman_drake.control.primitive import PrimitiveConfig, PrimitiveExecutor
from hacman_drake.perception.observer import PointCloudObserver
from hacman_drake.perception.point_cloud import PerceptionConfig
from hacman_drake.scenario import Scenario
from hacman_drake.station.builder import MakeStation, Station


@dc.dataclass
class TaskDiagram:
    """The built diagram and handles to its systems and ports (kept from the build, not looked up by name)."""

    diagram: Diagram
    station: Station
    executor: PrimitiveExecutor
    observer: PointCloudObserver
    observation_output: OutputPort
    status_output: OutputPort
    camera_image_outputs: tuple[str, ...]  # the station's image ports the observer reads
    command_input: InputPort | None = None  # open loop only
    query_object_output: OutputPort | None = None  # simulation only
    policy: object | None = None  # HACManPolicy when the diagram closes the loop
    goal_flow: object | None = None
    goal_input: InputPort | None = None  # closed loop: `goal_pose` or `goal_cloud`
    goal_source: str = "ground_truth"


def MakeTaskDiagram(
    scenario: Scenario,
    perception: PerceptionConfig | None = None,
    primitive: PrimitiveConfig | None = None,
    meshcat: Meshcat | None = None,
    policy=None,
    policy_period: float = 0.01,
    hardware: bool = False,
    lcm=None,
    goal_source: str | None = None,
    library=None,
) -> TaskDiagram:
    """Ports: input `primitive.command`; outputs `observation`, `executor.status`,
    `gripper.state`, and in simulation the station's `cheat.*` ports passed through.

    With `policy` (an object with `decide(obs)`), the loop is closed inside the diagram:
    observer -> GoalFlow -> HACManPolicy -> executor. The input is then the goal, `goal_pose`
    (RigidTransform, ground-truth flow) or `goal_cloud` (M x 3, registration), and `critic_map`,
    `goal_distance`, `policy.decisions`, `observation_with_flow` are exported too.

    `hardware=True` swaps the station for its LCM build (same ports). Everything built on top
    of it is the same code; only what the hardware cannot give changes: the object is segmented
    by the bin crop instead of labels, goal flow comes from registration, and the executor must
    move to pre-contact itself (`precontact_mode="move"`).

    `library` (control/primitives.Primitive instances) replaces the primitives the config names.
    A state-input policy (a state baseline) also gets the poses it observes (policy/state_input.py).
    """
    perception = perception or PerceptionConfig()
    if primitive is None:  # the policy's action layout, if it has one (a checkpoint trained with App. C options)
        from hacman_drake.control.primitives import configure

        layout = getattr(policy, "layout", None)
        primitive = configure(PrimitiveConfig(), layout) if layout is not None else PrimitiveConfig()
    goal_source = goal_source or ("registration" if hardware else "ground_truth")
    if hardware and (goal_source != "registration" or primitive.precontact_mode != "move"):
        raise ValueError("the hardware build needs goal_source='registration' and precontact_mode='move'")
    builder = DiagramBuilder()
    station = MakeStation(scenario, meshcat=meshcat, hardware=hardware, lcm=lcm)
    builder.AddNamedSystem("station", station.diagram)
    labels = None if hardware else {int(station.object_body.index())}
    observer = builder.AddNamedSystem(
        "observer",
        PointCloudObserver(scenario.cameras, scenario.bin_bounds, perception, object_labels=labels, use_labels=not hardware),
    )
    images = []
    for cam in scenario.cameras:
        for port in ("depth_image", "X_WC") if hardware else ("depth_image", "label_image", "X_WC"):
            name = f"{cam.name}.{port}"
            builder.Connect(station.diagram.GetOutputPort(name), observer.GetInputPort(name))
            if port != "X_WC":
                images.append(name)
    executor = builder.AddNamedSystem("executor", PrimitiveExecutor(primitive, scenario.gripper_home, library))
    builder.Connect(executor.get_desired_state_output_port(), station.diagram.GetInputPort("gripper.desired_state"))
    policy_system = goal_flow = None
    if policy is None:
        command_index = builder.ExportInput(executor.get_command_input_port(), "primitive.command")
    else:
        from hacman_drake.perception.goal_flow_system import GoalFlow
        from hacman_drake.policy.system import HACManPolicy

        if goal_source == "ground_truth":
            goal_flow = builder.AddNamedSystem("goal_flow", GoalFlow("ground_truth", int(station.object_body.index())))
            builder.Connect(station.diagram.GetOutputPort("cheat.body_poses"), goal_flow.GetInputPort("body_poses"))
            goal_index = builder.ExportInput(goal_flow.GetInputPort("goal_pose"), "goal_pose")
        else:
            goal_flow = builder.AddNamedSystem("goal_flow", GoalFlow("registration"))
            goal_index = builder.ExportInput(goal_flow.GetInputPort("goal_cloud"), "goal_cloud")
        builder.Connect(observer.get_observation_output_port(), goal_flow.GetInputPort("observation"))
        policy_system = builder.AddNamedSystem("policy", HACManPolicy(policy, period=policy_period, budget=0))
        builder.Connect(goal_flow.GetOutputPort("observation"), policy_system.GetInputPort("observation"))
        builder.Connect(executor.get_status_output_port(), policy_system.GetInputPort("executor.status"))
        if getattr(policy, "observes_state", False):
            _connect_pose_state(builder, station, policy, policy_system, goal_source, hardware)
        builder.Connect(policy_system.GetOutputPort("command"), executor.get_command_input_port())
        builder.ExportOutput(policy_system.GetOutputPort("critic_map"), "critic_map")
        builder.ExportOutput(policy_system.GetOutputPort("decisions"), "policy.decisions")
        builder.ExportOutput(goal_flow.GetOutputPort("goal_distance"), "goal_distance")
        builder.ExportOutput(goal_flow.GetOutputPort("observation"), "observation_with_flow")
    observation_index = builder.ExportOutput(observer.get_observation_output_port(), "observation")
    status_index = builder.ExportOutput(executor.get_status_output_port(), "executor.status")
    passthrough = ("gripper.state",) if hardware else ("gripper.state", "cheat.body_poses", "cheat.query_object", "cheat.contact_results")
    exported = {name: builder.ExportOutput(station.diagram.GetOutputPort(name), name) for name in passthrough}
    diagram = builder.Build()
    diagram.set_name("hacman_hardware_task" if hardware else "hacman_task")
    return TaskDiagram(
        diagram, station, executor, observer,
        observation_output=diagram.get_output_port(int(observation_index)),
        status_output=diagram.get_output_port(int(status_index)),
        camera_image_outputs=tuple(images),
        command_input=diagram.get_input_port(int(command_index)) if policy is None else None,
        query_object_output=None if hardware else diagram.get_output_port(int(exported["cheat.query_object"])),
        policy=policy_system, goal_flow=goal_flow,
        goal_input=None if policy is None else diagram.get_input_port(int(goal_index)),
        goal_source=goal_source,
    )


def _connect_pose_state(builder: DiagramBuilder, station: Station, policy, policy_system, goal_source: str,
                        hardware: bool) -> None:
    """A state baseline's input: the plant's object pose and the exported `goal_pose` (+ the gripper's
    state in delta mode) through PoseState, as the env builds its "state" observation."""
    from hacman_drake.policy.state_input import PoseState

    if hardware or goal_source != "ground_truth":
        raise ValueError("a state-input policy observes the object's and the goal's poses; only the simulated "
                         "station with goal_source='ground_truth' has them (no pose tracker is built)")
    delta = getattr(policy, "mode", "point") == "delta"
    pose_state = builder.AddNamedSystem("pose_state", PoseState(int(station.object_body.index()), with_gripper=delta))
    builder.Connect(station.diagram.GetOutputPort("cheat.body_poses"), pose_state.GetInputPort("body_poses"))
    builder.ConnectInput("goal_pose", pose_state.GetInputPort("goal_pose"))
    if delta:
        builder.Connect(station.diagram.GetOutputPort("gripper.state"), pose_state.GetInputPort("gripper.state"))
    builder.Connect(pose_state.GetOutputPort("state"), policy_system.GetInputPort("state"))
