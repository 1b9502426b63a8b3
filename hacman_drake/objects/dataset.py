"""The object index, the splits, and the env-facing API (`load_object_set`, `scaled_sdf`).

Reads only checked-in files: `models/objects/<name>/meta.yaml`, `.../stable_poses.npy` and
`models/objects/split.yaml`. Nothing here runs a simulation or a decomposition.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from hacman_drake import MODELS_DIR, REPO_ROOT, SDF_DIR  # noqa: F401  (SDF_DIR part of the contract)
from hacman_drake.objects.stable_poses import META, OBJECTS_DIR, ObjectMeta, load_stable_poses

SPLIT_FILE = OBJECTS_DIR / "split.yaml"
SPLITS = ("train", "unseen-instance", "unseen-category")
SINGLE_CUBE = "cube"
# The paper's Cylindrical Objects (App. A.1): a subset of each split, 9 / 3 / 4 objects, named
# `cylindrical-<split>`; `cylindrical` is all of it.
CYLINDRICAL = "cylindrical"
CYLINDRICAL_SETS = tuple(f"{CYLINDRICAL}-{s}" for s in SPLITS)


@dataclass
class ObjectSpec:
    name: str
    category: str
    split: str
    sdf_path: Path
    stable_poses: np.ndarray  # (K, 7) [qw, qx, qy, qz, x, y, z] of base_link on a table top at z = 0, xy = 0
    extent_m: np.ndarray  # (3,)
    mass_kg: float
    convex_pieces: int
    cylindrical: bool


def load_split(path: Path = SPLIT_FILE) -> dict[str, list[str]]:
    """split name -> object names (train, unseen-instance, unseen-category, reserve)."""
    if not path.is_file():
        return {}
    return {k: list(v) for k, v in (yaml.safe_load(path.read_text()).get("splits") or {}).items()}


def load_cylindrical(path: Path = SPLIT_FILE) -> dict[str, list[str]]:
    """split name -> the cylindrical subset's objects in it (split.yaml's `cylindrical` mapping)."""
    if not path.is_file():
        return {}
    data = yaml.safe_load(path.read_text()).get(CYLINDRICAL) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: `cylindrical` must map each split to its objects; rebuild with "
                         "`hacman-drake objects resplit`")
    return {k: list(v) for k, v in data.items()}


def object_set_for_split(train_set: str, split: str) -> str:
    """The object set to evaluate `split` on, for a variant that trains on `train_set`: the
    cylindrical variants stay within the cylindrical subset, every other variant uses the split."""
    if split not in SPLITS:
        raise KeyError(f"unknown split {split!r}; known: {list(SPLITS)}")
    return f"{CYLINDRICAL}-{split}" if train_set.startswith(CYLINDRICAL) else split


def common_categories(object_set: str, split_file: Path = SPLIT_FILE) -> set[str] | None:
    """Categories that the training split and the unseen-instance split share (the paper's Table 3
    "common categories" rows), for a set that is one of those splits; None for any other set."""
    family = CYLINDRICAL if object_set.startswith(CYLINDRICAL) else None
    split = object_set.removeprefix(f"{CYLINDRICAL}-") if family else object_set
    if split not in ("train", "unseen-instance"):
        return None
    groups = load_cylindrical(split_file) if family else load_split(split_file)
    cats = {s: {ObjectMeta.load(OBJECTS_DIR / n).category for n in groups.get(s, [])}
            for s in ("train", "unseen-instance")}
    return cats["train"] & cats["unseen-instance"]


def object_dirs(root: Path = OBJECTS_DIR) -> dict[str, Path]:
    if not root.is_dir():
        return {}
    return {p.name: p for p in sorted(root.iterdir()) if (p / META).is_file()}


def _split_of(splits: dict[str, list[str]]) -> dict[str, str]:
    out = {SINGLE_CUBE: "single-cube"}
    for split, names in splits.items():
        for n in names:
            out[n] = split
    return out


def load_spec(name: str, root: Path = OBJECTS_DIR, split_file: Path = SPLIT_FILE) -> ObjectSpec:
    dirs = object_dirs(root)
    if name not in dirs:
        raise KeyError(f"unknown object {name!r}; known objects: {sorted(dirs)}")
    meta = ObjectMeta.load(dirs[name])
    split = _split_of(load_split(split_file)).get(name, "imported" if meta.source == "imported" else "reserve")
    return ObjectSpec(
        name=meta.name,
        category=meta.category,
        split=split,
        sdf_path=(Path(root).parents[1] / meta.sdf).resolve(),  # meta.sdf is relative to the repo root
        stable_poses=load_stable_poses(dirs[name]),
        extent_m=np.asarray(meta.extent_m, float),
        mass_kg=float(meta.mass_kg),
        convex_pieces=int(meta.convex_pieces),
        cylindrical=bool(meta.cylindrical),
    )


def set_names() -> list[str]:
    return ["single-cube", CYLINDRICAL, *CYLINDRICAL_SETS, "all", *SPLITS]


def object_set_members(name: str, root: Path = OBJECTS_DIR, split_file: Path = SPLIT_FILE) -> list[str]:
    splits = load_split(split_file)
    if name == "single-cube":
        return [SINGLE_CUBE]
    if name in SPLITS:
        return list(splits.get(name, []))
    if name == "all":
        return [n for s in SPLITS for n in splits.get(s, [])]
    if name == CYLINDRICAL or name in CYLINDRICAL_SETS:
        cyl = load_cylindrical(split_file)
        return [n for s in SPLITS if name in (CYLINDRICAL, f"{CYLINDRICAL}-{s}") for n in cyl.get(s, [])]
    if name in object_dirs(root):
        return [name]
    raise KeyError(
        f"unknown object set {name!r}; known sets: {set_names()}; known objects: {sorted(object_dirs(root))}"
    )


def load_object_set(name: str, root: Path = OBJECTS_DIR, split_file: Path = SPLIT_FILE) -> list[ObjectSpec]:
    """Objects of a named set (`single-cube`, `all`, a split, `cylindrical`, `cylindrical-<split>`) or
    one object by name."""
    members = object_set_members(name, root, split_file)
    if not members:
        raise KeyError(f"object set {name!r} is empty; run `hacman-drake objects build`")
    return [load_spec(n, root, split_file) for n in members]


_SCALE_XML = re.compile(r"\s*<scale>[^<]*</scale>")


def scaled_sdf(spec: ObjectSpec, scale: float, out_dir: Path) -> Path:
    """A copy of the object's SDF at `scale` (size randomisation), reusing its convex pieces.

    Every mesh gets `<scale>`, box primitives get scaled sizes, mass scales by s^3 and inertia
    by s^5 (uniform density). Mesh URIs become absolute so the copy may live anywhere.
    """
    if not 0.05 < scale < 20:
        raise ValueError(f"scale {scale} is outside a sane range")
    src = Path(spec.sdf_path)
    text = src.read_text()
    base = src.parent

    def absolute(m: re.Match) -> str:
        uri = m.group(1)
        if "://" not in uri and not uri.startswith("/"):
            uri = (base / uri).resolve().as_uri()
        return f"<uri>{uri}</uri>"

    text = re.sub(r"<uri>\s*([^<]+?)\s*</uri>", absolute, text)
    text = _SCALE_XML.sub("", text)
    text = re.sub(r"(<uri>[^<]*</uri>)", rf"\1<scale>{scale:.6g} {scale:.6g} {scale:.6g}</scale>", text)

    def scaled_numbers(m: re.Match, power: int) -> str:
        vals = " ".join(f"{float(v) * scale**power:.6e}" for v in m.group(2).split())
        return f"{m.group(1)}{vals}{m.group(3)}"

    text = re.sub(r"(<size>)([^<]+)(</size>)", lambda m: scaled_numbers(m, 1), text)
    text = re.sub(r"(<mass>)([^<]+)(</mass>)", lambda m: scaled_numbers(m, 3), text)
    text = re.sub(r"(<i(?:xx|yy|zz|xy|xz|yz)>)([^<]+)(</i(?:xx|yy|zz|xy|xz|yz)>)", lambda m: scaled_numbers(m, 5), text)
    # The inertial pose (COM offset) and any link/collision/visual pose translations scale by s.
    def scaled_pose(m: re.Match) -> str:
        v = [float(x) for x in m.group(2).split()]
        v[:3] = [x * scale for x in v[:3]]
        return f"{m.group(1)}{' '.join(f'{x:.6g}' for x in v)}{m.group(3)}"

    text = re.sub(r"(<pose[^>]*>)([^<]+)(</pose>)", scaled_pose, text)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / f"{spec.name}_s{scale:.3f}.sdf"
    out.write_text(text)
    return out
