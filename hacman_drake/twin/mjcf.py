"""MJCF for the bin task, emitted from the scene description (`scene.TaskScene`).

Mapping from the Drake station (see also hacman_drake/twin/README.md):

* Bodies. Table and bin are jointless bodies under the world (static, as Drake's welds). The
  gripper is the same six-joint chain: slide x, y, z then hinge roll, pitch, yaw through the
  same near-massless links, the 0.73 kg hand last; one `motor` actuator per joint (ctrlrange =
  the SDF effort limit) carries the impedance torque the backend computes each MuJoCo step. The
  object is a free body. Masses, COM poses and full inertias are copied from the SDF
  (`inertiafromgeom="false"`), so MuJoCo never derives inertia from the shapes.
* Geometry. Each SDF collision becomes a geom in group 3, each SDF visual a geom in group 1 that
  does not collide; cameras ray-cast group 1 only, as Drake renders perception (visual) geometry.
  Convex mesh pieces become MuJoCo mesh geoms (MuJoCo collides the convex hull of a mesh, which
  for a piece declared convex is the piece itself).
* Contact pairs are explicit (`<contact><pair>`): object pieces against the table, bin walls and
  gripper; the gripper against the table and walls (every geom has contype = conaffinity = 0).
  Explicit pairs let each pair carry Drake's combined friction: Drake combines two geometries'
  mu_dynamic as 2 mu1 mu2 / (mu1 + mu2), MuJoCo would take the max; the lagged discrete solver
  uses mu_dynamic only, so it maps to MuJoCo's sliding friction. condim 3 (no torsional or rolling
  friction: Drake has none either, the spin resistance of a face contact comes from the spread of
  the contact patch in Drake and from MuJoCo's multiple contact points here; MuJoCo's corner
  points resist spin about 2x more than Drake's uniform-pressure patch, measured in the README),
  elliptic cones.
* Stiffness. Drake's compliant hydroelastic cube (E = 1e7 Pa, 6 cm) on a rigid table is a
  contact stiffness of about E A / h = 1e7 * 0.0036 / 0.03 = 1.2e6 N/m (sub-micron sag). MuJoCo's
  soft constraints cannot be that stiff and stable at a useful step: the time constant must stay
  >= 2 timesteps. The twin uses the stiffest stable setting, solref = (2 dt, 1) (critically damped,
  no bounce, as Hunt-Crossley dissipation 3 s/m at push speeds) and solimp = (0.5, 0.99, 0.2 mm):
  half impedance at first touch, 0.99 within 0.2 mm. Starting at 0.95 (as before) the stiff
  constraint chatters step to step while the cube slides (vertical velocity +-0.4 x the sliding
  speed, the table force alternating between 0 and 4 m g), which flips the friction at the finger:
  a finger sliding up the cube's face pushed it *down* on average (-0.17 N per N of push, Coulomb
  gives +0.545 up) and the cube never tipped where the quasi-static reference and Drake tip it
  (twin/tipping.py, tests/twin/test_tipping.py). The cost is resting sag: 52 um instead of 2 um.
* Time. Drake steps the plant at 10 ms; the twin steps MuJoCo at 2 ms (5 substeps per 10 ms
  control period) because MuJoCo's contact at 10 ms would need a 20 ms time constant.
"""

from __future__ import annotations

import dataclasses as dc
from xml.sax.saxutils import quoteattr

import numpy as np

from hacman_drake.station.cameras import camera_pose, fov_y_deg
from hacman_drake.station.parking import parking_pose
from hacman_drake.twin.scene import Geom, Link, Model, Pose, TaskScene, matrix_to_quat

VISUAL_GROUP = 1
COLLISION_GROUP = 3
GRIPPER = "gripper"
OBJECT = "object"


def scene_object_prefix(i: int) -> str:
    """The MJCF name prefix of scene object i (clutter), as Drake's `scene{i}::` model scope."""
    return f"scene{i}"


@dc.dataclass
class TwinPhysics:
    """MuJoCo's solver and contact settings for the twin (the mapping is argued in the module doc)."""

    timestep: float = 0.002
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    condim: int = 3
    impratio: float = 1.0
    # None -> (2 * timestep, 1.0): the stiffest time constant MuJoCo keeps stable.
    solref: tuple[float, float] | None = None
    solimp: tuple[float, float, float, float, float] = (0.5, 0.99, 0.0002, 0.5, 2.0)
    multiccd: bool = True  # several contact points between convex meshes (flat faces resting)
    iterations: int = 50
    torsional_friction: float = 0.0
    rolling_friction: float = 0.0

    def solref_values(self) -> tuple[float, float]:
        return self.solref if self.solref is not None else (2.0 * self.timestep, 1.0)


def combined_friction(mu1: float, mu2: float) -> float:
    """Drake's rule for two geometries' friction coefficients (harmonic-style mean)."""
    return 0.0 if mu1 + mu2 <= 0 else 2.0 * mu1 * mu2 / (mu1 + mu2)


def geom_name(model: str, geom: Geom) -> str:
    return f"{model}/{geom.name}"


def _v(x) -> str:
    return " ".join(f"{float(a):.9g}" for a in np.ravel(x))


def _mesh_asset(model: str, g: Geom) -> str:
    return f"{model}/{g.name}/mesh"


def _geom_xml(model: str, g: Geom) -> str:
    attrs = {"name": geom_name(model, g), "pos": _v(g.pose.xyz), "quat": _v(g.pose.quat), "contype": "0", "conaffinity": "0"}
    if g.kind == "box":
        attrs.update(type="box", size=_v(0.5 * g.size))
    elif g.kind == "sphere":
        attrs.update(type="sphere", size=_v(g.size[:1]))
    elif g.kind == "cylinder":
        attrs.update(type="cylinder", size=_v([g.size[0], 0.5 * g.size[1]]))
    else:
        attrs.update(type="mesh", mesh=_mesh_asset(model, g))
    if g.collision:
        attrs.update(group=str(COLLISION_GROUP), rgba="0.5 0.5 0.9 0.3")
    else:
        attrs.update(group=str(VISUAL_GROUP), rgba=_v(g.rgba if g.rgba is not None else [0.7, 0.7, 0.7, 1]))
    return "<geom " + " ".join(f"{k}={quoteattr(v)}" for k, v in attrs.items()) + "/>"


def _inertial_xml(link: Link) -> str:
    # MJCF's fullinertia is expressed in the body frame (no quat with it): rotate the SDF's.
    R = link.inertial.com.R
    I = R @ link.inertial.inertia @ R.T
    return (
        f'<inertial pos="{_v(link.inertial.com.xyz)}" mass="{link.inertial.mass:.9g}" '
        f'fullinertia="{_v([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])}"/>'
    )


def _relative(parent: Pose, child: Pose) -> Pose:
    return Pose(parent.R.T @ (child.xyz - parent.xyz), parent.R.T @ child.R)


def _static_body(model: Model) -> list[str]:
    out = []
    for link in model.links:
        out.append(f'<body name="{model.name}/{link.name}" pos="{_v(link.pose.xyz)}" quat="{_v(link.pose.quat)}">')
        out += [_geom_xml(model.name, g) for g in link.geoms]
        out.append("</body>")
    return out


def _gripper_chain(model: Model) -> list[str]:
    """Nested bodies along the joint chain from the world; each joint sits at its child's origin."""
    by_parent = {j.parent: j for j in model.joints}
    out, closers, parent, parent_pose = [], 0, "world", Pose()
    while parent in by_parent:
        j = by_parent[parent]
        link = model.link(j.child)
        rel = _relative(parent_pose, link.pose)
        out.append(f'<body name="{GRIPPER}/{link.name}" pos="{_v(rel.xyz)}" quat="{_v(rel.quat)}">')
        jtype = "slide" if j.kind == "prismatic" else "hinge"
        out.append(f'<joint name="{GRIPPER}/{j.name}" type="{jtype}" axis="{_v(j.axis)}" limited="false" armature="0" damping="0"/>')
        out.append(_inertial_xml(link))
        out += [_geom_xml(GRIPPER, g) for g in link.geoms]
        closers += 1
        parent, parent_pose = j.child, link.pose
    out += ["</body>"] * closers
    return out


def _object_body(model: Model, prefix: str = OBJECT, pos: np.ndarray | None = None) -> list[str]:
    link = model.links[0]
    where = "" if pos is None else f' pos="{_v(pos)}"'
    out = [f'<body name="{prefix}/{link.name}"{where}>', f'<freejoint name="{prefix}/free"/>', _inertial_xml(link)]
    out += [_geom_xml(prefix, g) for g in link.geoms]
    out.append("</body>")
    return out


def _camera_xml(spec) -> str:
    X = camera_pose(spec).GetAsMatrix4()
    x_axis, y_down = X[:3, 0], X[:3, 1]
    # MuJoCo cameras look along -z with +y up; Drake's along +z with +y down.
    return f'<camera name="{spec.name}" pos="{_v(X[:3, 3])}" xyaxes="{_v(np.r_[x_axis, -y_down])}" fovy="{fov_y_deg(spec):.9g}"/>'


def _collisions(link_geoms: list[tuple[str, Geom]]) -> list[tuple[str, Geom]]:
    return [(m, g) for m, g in link_geoms if g.collision]


def _pairs(scene: TaskScene, physics: TwinPhysics) -> list[str]:
    fixed = _collisions([(m.name, g) for m in scene.fixed_models for link in m.links for g in link.geoms])
    grip = _collisions([(GRIPPER, g) for link in scene.gripper.links for g in link.geoms])
    obj = _collisions([(OBJECT, g) for g in scene.object.links[0].geoms])
    groups = [(obj, fixed), (obj, grip), (grip, fixed)]
    # Clutter: each scene object against the fixed models, the gripper, the target and the
    # scene objects before it (after the target's pairs, so a scene without clutter is unchanged).
    clutter = [_collisions([(scene_object_prefix(i), g) for g in m.links[0].geoms])
               for i, m in enumerate(scene.scene_objects)]
    for i, s in enumerate(clutter):
        groups += [(s, fixed), (s, grip), (s, obj)] + [(s, clutter[j]) for j in range(i)]
    out = []
    solref, solimp = _v(physics.solref_values()), _v(physics.solimp)
    for group_a, group_b in groups:
        for ma, ga in group_a:
            for mb, gb in group_b:
                mu = combined_friction(ga.contact.mu_dynamic, gb.contact.mu_dynamic)
                friction = _v([mu, mu, physics.torsional_friction, physics.rolling_friction, physics.rolling_friction])
                out.append(
                    f'<pair geom1="{geom_name(ma, ga)}" geom2="{geom_name(mb, gb)}" condim="{physics.condim}" '
                    f'friction="{friction}" solref="{solref}" solimp="{solimp}"/>'
                )
    return out


def _mesh_assets(scene: TaskScene) -> list[str]:
    out = []
    models = [(m.name, m) for m in scene.fixed_models] + [(GRIPPER, scene.gripper), (OBJECT, scene.object)]
    models += [(scene_object_prefix(i), m) for i, m in enumerate(scene.scene_objects)]
    for name, model in models:
        for link in model.links:
            for g in link.geoms:
                if g.kind == "mesh":
                    # inertia="shell": the mesh's own inertia is unused (explicit inertials) and shell
                    # accepts thin or open pieces that a volume computation would reject.
                    out.append(
                        f'<mesh name="{_mesh_asset(name, g)}" file={quoteattr(str(g.mesh_path))} scale="{_v(g.mesh_scale)}" inertia="shell"/>'
                    )
    return out


def emit_mjcf(scene: TaskScene, physics: TwinPhysics | None = None) -> str:
    """The whole task as one MJCF string (mesh files referenced by absolute path)."""
    physics = physics or TwinPhysics()
    w = max(c.width for c in scene.cameras)
    h = max(c.height for c in scene.cameras)
    lines = [
        '<mujoco model="hacman_twin">',
        '<compiler angle="radian" inertiafromgeom="false" autolimits="true" boundmass="0" boundinertia="0"/>',
        f'<option timestep="{physics.timestep:.9g}" gravity="{_v(scene.gravity)}" integrator="{physics.integrator}" '
        f'cone="{physics.cone}" impratio="{physics.impratio:.9g}" iterations="{physics.iterations}">',
        f'<flag multiccd="{"enable" if physics.multiccd else "disable"}"/>',
        "</option>",
        f'<visual><global offwidth="{w}" offheight="{h}"/><map znear="0.01" zfar="50"/></visual>',
        "<asset>",
        *_mesh_assets(scene),
        "</asset>",
        "<worldbody>",
        '<light name="top" pos="0 0 2" dir="0 0 -1" directional="true"/>',
    ]
    for model in scene.fixed_models:
        lines += _static_body(model)
    lines += _gripper_chain(scene.gripper)
    lines += _object_body(scene.object)
    for i, m in enumerate(scene.scene_objects):  # parked off the table, as in the Drake station
        lines += _object_body(m, scene_object_prefix(i), parking_pose(i)[:3, 3])
    lines += [_camera_xml(c) for c in scene.cameras]
    lines += ["</worldbody>", "<contact>", *_pairs(scene, physics), "</contact>", "<actuator>"]
    for j in scene.gripper.joints:
        limit = f' ctrlrange="{-j.effort:.9g} {j.effort:.9g}"' if j.effort is not None else ""
        lines.append(f'<motor name="{GRIPPER}/{j.name}" joint="{GRIPPER}/{j.name}" gear="1"{limit}/>')
    lines += ["</actuator>", "</mujoco>", ""]
    return "\n".join(lines)


def gripper_joint_names(scene: TaskScene) -> list[str]:
    return [f"{GRIPPER}/{j.name}" for j in scene.gripper.joints]


def object_body_name(scene: TaskScene) -> str:
    return f"{OBJECT}/{scene.object.links[0].name}"


def scene_object_body_names(scene: TaskScene) -> list[str]:
    return [f"{scene_object_prefix(i)}/{m.links[0].name}" for i, m in enumerate(scene.scene_objects)]


def object_pose7(X_WO: np.ndarray) -> np.ndarray:
    """A 4x4 pose as a MuJoCo free-joint qpos (x y z qw qx qy qz)."""
    return np.r_[X_WO[:3, 3], matrix_to_quat(X_WO[:3, :3])]
