"""One engine-neutral scene description of the bin task, read from the project's SDF files.

The SDF files are today's source of truth for the station, so the twin parses them (plain XML,
no Drake) into these dataclasses; `mjcf.py` emits MuJoCo XML from them and `to_sdf` writes SDF
back, so Drake and MuJoCo can both be fed from one description. Only the SDF subset the project
writes is understood (links, inertials, box/sphere/cylinder/mesh geometry, Drake proximity
properties, prismatic/revolute joints); anything else is a clear error, not a silent skip.
"""

from __future__ import annotations

import dataclasses as dc
import xml.etree.ElementTree as ET
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
from pydrake.systems.sensors import CameraConfig

from hacman_drake.poses import matrix_to_quat, matrix_to_rpy, quat_to_matrix, rpy_to_matrix  # noqa: F401 (re-exported)
from hacman_drake.scenario import Scenario

DRAKE_NS = "http://drake.mit.edu"
_D = f"{{{DRAKE_NS}}}"
GEOMETRY_KINDS = ("box", "sphere", "cylinder", "mesh")


class SceneError(ValueError):
    """An SDF file uses something the scene description does not model."""


@dc.dataclass
class Pose:
    """A frame in its parent: position and rotation matrix."""

    xyz: np.ndarray = dc.field(default_factory=lambda: np.zeros(3))
    R: np.ndarray = dc.field(default_factory=lambda: np.eye(3))

    @classmethod
    def from_sdf(cls, text: str | None) -> "Pose":
        if text is None or not text.strip():
            return cls()
        v = [float(x) for x in text.split()]
        if len(v) != 6:
            raise SceneError(f"pose {text!r}: expected 'x y z roll pitch yaw'")
        return cls(np.array(v[:3]), rpy_to_matrix(np.array(v[3:])))

    @property
    def quat(self) -> np.ndarray:
        return matrix_to_quat(self.R)

    def to_sdf(self) -> str:
        return " ".join(f"{x:.9g}" for x in (*self.xyz, *matrix_to_rpy(self.R)))


@dc.dataclass
class Contact:
    """Drake proximity properties of a collision geometry (moduli in Pa, dissipation in s/m)."""

    mu_dynamic: float = 0.5
    mu_static: float = 0.5
    compliant: bool = False  # compliant (True) or rigid hydroelastic
    hydroelastic_modulus: float | None = None
    hunt_crossley_dissipation: float | None = None
    mesh_resolution_hint: float | None = None


@dc.dataclass
class Geom:
    """One collision or visual shape. `size`: box full extents; sphere (r,); cylinder (r, length)."""

    name: str
    kind: str  # box | sphere | cylinder | mesh
    pose: Pose
    collision: bool
    size: np.ndarray = dc.field(default_factory=lambda: np.zeros(0))
    mesh_path: Path | None = None
    mesh_scale: np.ndarray = dc.field(default_factory=lambda: np.ones(3))
    declare_convex: bool = False
    contact: Contact | None = None  # collision geometry only
    rgba: np.ndarray | None = None  # visual geometry only


@dc.dataclass
class Inertial:
    mass: float
    com: Pose  # inertial frame in the link frame
    inertia: np.ndarray  # 3x3 about the COM, in the inertial frame


@dc.dataclass
class Link:
    name: str
    pose: Pose  # in the model frame
    inertial: Inertial
    geoms: list[Geom]


@dc.dataclass
class Joint:
    name: str
    kind: str  # prismatic | revolute
    parent: str  # link name or "world"
    child: str
    axis: np.ndarray  # unit, in the child link frame (the joint frame is at the child origin)
    effort: float | None = None


@dc.dataclass
class Model:
    name: str
    links: list[Link]
    joints: list[Joint]
    source: Path | None = None

    def link(self, name: str) -> Link:
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(f"model {self.name!r} has no link {name!r}")

    @property
    def total_mass(self) -> float:
        return float(sum(link.inertial.mass for link in self.links))


def _floats(el: ET.Element | None, n: int | None = None) -> np.ndarray:
    if el is None or el.text is None:
        raise SceneError("missing numeric element")
    v = np.array([float(x) for x in el.text.split()])
    if n is not None and len(v) != n:
        raise SceneError(f"<{el.tag}> needs {n} numbers, got {len(v)}")
    return v


def _check_relative_to(el: ET.Element | None) -> None:
    if el is not None and el.get("relative_to") not in (None, "", "__model__"):
        raise SceneError(f"pose relative_to={el.get('relative_to')!r} is not supported")


def _resolve_uri(uri: str, base: Path) -> Path:
    uri = uri.strip()
    if uri.startswith("file://"):
        return Path(unquote(urlparse(uri).path))
    if "://" in uri:
        raise SceneError(f"mesh uri {uri!r}: only relative paths and file:// are supported")
    p = Path(uri)
    return p if p.is_absolute() else (base / p).resolve()


def _parse_geometry(geom_el: ET.Element, base: Path) -> dict:
    shapes = [c for c in geom_el if c.tag in GEOMETRY_KINDS]
    if len(shapes) != 1:
        raise SceneError(f"geometry must hold one of {GEOMETRY_KINDS}, found {[c.tag for c in geom_el]}")
    s = shapes[0]
    if s.tag == "box":
        return dict(kind="box", size=_floats(s.find("size"), 3))
    if s.tag == "sphere":
        return dict(kind="sphere", size=_floats(s.find("radius"), 1))
    if s.tag == "cylinder":
        return dict(kind="cylinder", size=np.r_[_floats(s.find("radius"), 1), _floats(s.find("length"), 1)])
    scale = np.ones(3) if s.find("scale") is None else _floats(s.find("scale"), 3)
    return dict(
        kind="mesh",
        mesh_path=_resolve_uri(s.findtext("uri", ""), base),
        mesh_scale=scale,
        declare_convex=s.find(f"{_D}declare_convex") is not None,
    )


def _parse_contact(col_el: ET.Element) -> Contact:
    props = col_el.find(f"{_D}proximity_properties")
    c = Contact()
    if props is None:
        return c

    def num(tag: str) -> float | None:
        t = props.findtext(f"{_D}{tag}")
        return None if t is None else float(t)

    c.mu_dynamic = num("mu_dynamic") if num("mu_dynamic") is not None else c.mu_dynamic
    c.mu_static = num("mu_static") if num("mu_static") is not None else c.mu_dynamic
    c.compliant = props.find(f"{_D}compliant_hydroelastic") is not None
    c.hydroelastic_modulus = num("hydroelastic_modulus")
    c.hunt_crossley_dissipation = num("hunt_crossley_dissipation")
    c.mesh_resolution_hint = num("mesh_resolution_hint")
    return c


def _parse_inertial(el: ET.Element | None) -> Inertial:
    if el is None:  # SDFormat default: 1 kg, unit inertia
        return Inertial(1.0, Pose(), np.eye(3))
    _check_relative_to(el.find("pose"))
    i = el.find("inertia")
    get = lambda t: float(i.findtext(t, "0")) if i is not None else (1.0 if t in ("ixx", "iyy", "izz") else 0.0)  # noqa: E731
    I = np.array(
        [[get("ixx"), get("ixy"), get("ixz")], [get("ixy"), get("iyy"), get("iyz")], [get("ixz"), get("iyz"), get("izz")]]
    )
    return Inertial(float(el.findtext("mass", "1")), Pose.from_sdf(el.findtext("pose")), I)


def _parse_link(el: ET.Element, base: Path) -> Link:
    geoms = []
    for tag in ("collision", "visual"):
        for g in el.findall(tag):
            _check_relative_to(g.find("pose"))
            rgba = None
            if tag == "visual":
                diffuse = g.find("material/diffuse")
                rgba = _floats(diffuse) if diffuse is not None else np.array([0.7, 0.7, 0.7, 1.0])
                if len(rgba) == 3:
                    rgba = np.r_[rgba, 1.0]
            geoms.append(
                Geom(
                    name=g.get("name", f"{tag}_{len(geoms)}"),
                    pose=Pose.from_sdf(g.findtext("pose")),
                    collision=tag == "collision",
                    contact=_parse_contact(g) if tag == "collision" else None,
                    rgba=rgba,
                    **_parse_geometry(g.find("geometry"), base),
                )
            )
    _check_relative_to(el.find("pose"))
    return Link(el.get("name"), Pose.from_sdf(el.findtext("pose")), _parse_inertial(el.find("inertial")), geoms)


def _parse_joint(el: ET.Element) -> Joint:
    kind = el.get("type")
    if kind not in ("prismatic", "revolute"):
        raise SceneError(f"joint {el.get('name')!r} of type {kind!r} is not supported")
    if el.findtext("pose"):
        raise SceneError(f"joint {el.get('name')!r}: joint poses are not supported")
    axis_el = el.find("axis")
    xyz_el = axis_el.find("xyz")
    if xyz_el is not None and xyz_el.get("expressed_in") not in (None, ""):
        raise SceneError("axis expressed_in is not supported")
    axis = _floats(xyz_el, 3)
    effort = axis_el.findtext("limit/effort")
    return Joint(
        el.get("name"), kind, el.findtext("parent"), el.findtext("child"), axis / np.linalg.norm(axis),
        None if effort is None else float(effort),
    )


def parse_sdf(path: str | Path) -> Model:
    """The single model of an SDF file as a `Model`."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"no SDF file at {path}")
    root = ET.parse(path).getroot()
    models = root.findall("model")
    if len(models) != 1:
        raise SceneError(f"{path} must hold exactly one <model>, found {len(models)}")
    m = models[0]
    if m.findtext("pose") and np.any(Pose.from_sdf(m.findtext("pose")).xyz) or m.find("include") is not None:
        raise SceneError(f"{path}: model poses and includes are not supported")
    links = [_parse_link(el, path.parent) for el in m.findall("link")]
    joints = [_parse_joint(el) for el in m.findall("joint")]
    return Model(m.get("name"), links, joints, path)


@dc.dataclass
class TaskScene:
    """Everything both engines need: the four models plus the scenario's cameras, gravity and home,
    and the clutter (scene objects: free single-link models, obstacles without a goal)."""

    table: Model
    bin: Model
    gripper: Model
    object: Model
    cameras: list[CameraConfig]
    gravity: np.ndarray
    gripper_home: np.ndarray
    scene_objects: list[Model] = dc.field(default_factory=list)

    @property
    def fixed_models(self) -> list[Model]:
        return [self.table, self.bin]


def scene_from_scenario(scenario: Scenario, object_sdf: str | Path | None = None) -> TaskScene:
    """Parse the scenario's SDF files (the object from `object_sdf` if given) into one scene."""
    obj = parse_sdf(object_sdf or scenario.object_sdf)
    scene_objects = [parse_sdf(p) for p in scenario.scene_object_sdfs]
    for m in (obj, *scene_objects):
        if len(m.links) != 1 or m.joints:
            raise SceneError(f"object model {m.source} must be a single free link")
    gripper = parse_sdf(scenario.gripper_sdf)
    if [j.kind for j in gripper.joints] != ["prismatic"] * 3 + ["revolute"] * 3:
        raise SceneError("the gripper must be a chain of 3 prismatic then 3 revolute joints")
    return TaskScene(
        table=parse_sdf(scenario.table_sdf),
        bin=parse_sdf(scenario.bin_sdf),
        gripper=gripper,
        object=obj,
        cameras=list(scenario.cameras),
        gravity=np.asarray(scenario.gravity, float),
        gripper_home=np.asarray(scenario.gripper_home, float),
        scene_objects=scene_objects,
    )


# -- SDF out: the same description written back, so a scene edited in Python can feed Drake too ---
def _geometry_sdf(g: Geom) -> str:
    if g.kind == "box":
        return f"<box><size>{' '.join(f'{x:.9g}' for x in g.size)}</size></box>"
    if g.kind == "sphere":
        return f"<sphere><radius>{g.size[0]:.9g}</radius></sphere>"
    if g.kind == "cylinder":
        return f"<cylinder><radius>{g.size[0]:.9g}</radius><length>{g.size[1]:.9g}</length></cylinder>"
    scale = "" if np.allclose(g.mesh_scale, 1.0) else f"<scale>{' '.join(f'{x:.9g}' for x in g.mesh_scale)}</scale>"
    convex = "<drake:declare_convex/>" if g.declare_convex else ""
    return f"<mesh><uri>{Path(g.mesh_path).as_uri()}</uri>{scale}{convex}</mesh>"


def _contact_sdf(c: Contact) -> str:
    parts = ["<drake:compliant_hydroelastic/>" if c.compliant else "<drake:rigid_hydroelastic/>"]
    for tag in ("hydroelastic_modulus", "mesh_resolution_hint", "hunt_crossley_dissipation", "mu_dynamic", "mu_static"):
        v = getattr(c, tag)
        if v is not None:
            parts.append(f"<drake:{tag}>{v:.9g}</drake:{tag}>")
    return f"<drake:proximity_properties>{''.join(parts)}</drake:proximity_properties>"


def to_sdf(model: Model) -> str:
    """SDFormat 1.9 text of `model` (mesh URIs absolute), loadable by Drake's parser."""
    out = ['<?xml version="1.0"?>', f'<sdf version="1.9" xmlns:drake="{DRAKE_NS}">', f'<model name="{model.name}">']
    for link in model.links:
        I = link.inertial.inertia
        out.append(f'<link name="{link.name}"><pose>{link.pose.to_sdf()}</pose>')
        out.append(
            f"<inertial><pose>{link.inertial.com.to_sdf()}</pose><mass>{link.inertial.mass:.9g}</mass><inertia>"
            f"<ixx>{I[0, 0]:.9g}</ixx><iyy>{I[1, 1]:.9g}</iyy><izz>{I[2, 2]:.9g}</izz>"
            f"<ixy>{I[0, 1]:.9g}</ixy><ixz>{I[0, 2]:.9g}</ixz><iyz>{I[1, 2]:.9g}</iyz></inertia></inertial>"
        )
        for g in link.geoms:
            tag = "collision" if g.collision else "visual"
            extra = _contact_sdf(g.contact) if g.collision else (
                f"<material><diffuse>{' '.join(f'{x:.4g}' for x in g.rgba)}</diffuse></material>" if g.rgba is not None else ""
            )
            out.append(f'<{tag} name="{g.name}"><pose>{g.pose.to_sdf()}</pose><geometry>{_geometry_sdf(g)}</geometry>{extra}</{tag}>')
        out.append("</link>")
    for j in model.joints:
        effort = "" if j.effort is None else f"<limit><effort>{j.effort:.9g}</effort></limit>"
        out.append(
            f'<joint name="{j.name}" type="{j.kind}"><parent>{j.parent}</parent><child>{j.child}</child>'
            f"<axis><xyz>{' '.join(f'{x:.9g}' for x in j.axis)}</xyz>{effort}</axis></joint>"
        )
    out += ["</model>", "</sdf>", ""]
    return "\n".join(out)
