"""Per-object metadata and the stable-pose cache next to the object's meshes.

`models/objects/<name>/meta.yaml` holds what the index needs (category, mass, extent, pieces,
drop statistics) and `stable_poses.npy` the (K, 7) resting poses. Both are written together by
`record_drops`, atomically enough for a cache: the npy first, then the yaml that points to it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from hacman_drake import MODELS_DIR, REPO_ROOT
from hacman_drake.objects.stability import DropConfig, DropPool, DropResult, DropRig, run_drops

OBJECTS_DIR = MODELS_DIR / "objects"
META = "meta.yaml"
POSES = "stable_poses.npy"


@dataclass
class ObjectMeta:
    name: str
    category: str
    cylindrical: bool
    source: str  # "procedural", "imported" or "primitive"
    sdf: str  # path relative to the repository root
    mass_kg: float
    extent_m: list[float]
    convex_pieces: int
    volume_error: float = 0.0  # |union(pieces) - mesh| / mesh volume
    decomposition: str = "none"
    flatness: float = 1.0  # second-smallest / smallest OBB extent
    volume_m3: float = 0.0
    drops: dict = field(default_factory=dict)  # n, seed, unstable, unstable_fraction, settle_s
    generator: dict = field(default_factory=dict)  # family + seed, or the imported file

    def save(self, obj_dir: Path) -> None:
        obj_dir.mkdir(parents=True, exist_ok=True)
        (obj_dir / META).write_text(yaml.safe_dump(asdict(self), sort_keys=False))

    @staticmethod
    def load(obj_dir: Path) -> "ObjectMeta":
        return ObjectMeta(**yaml.safe_load((obj_dir / META).read_text()))


def repo_relative(path: Path) -> str:
    return Path(path).resolve().relative_to(REPO_ROOT.resolve()).as_posix()


def record_drops(meta: ObjectMeta, obj_dir: Path, sdf_path: Path, n: int, seed: int,
                 cfg: DropConfig = DropConfig(), pool: DropPool | None = None,
                 progress: Callable[[int], None] | None = None) -> DropResult:
    """Drop the object `n` times from seeded random poses; cache stable poses and statistics.

    `sdf_path` is where the SDF is now (a staging folder during import); its meshes must resolve.
    """
    rig = DropRig(sdf_path, cfg)
    result = run_drops(sdf_path, n, seed, cfg, progress=progress, rig=rig, pool=pool)
    poses = result.stable_poses()
    obj_dir.mkdir(parents=True, exist_ok=True)
    np.save(obj_dir / POSES, poses.astype(np.float64))
    meta.drops = {
        "n": int(n),
        "seed": int(seed),
        "unstable": int((~result.stable).sum()),
        "unstable_fraction": round(float(result.unstable_fraction), 4),
        "settle_s": cfg.settle_s,
        "time_step_s": cfg.time_step_s,
        "median_settle_time_s": float(np.nanmedian(result.settle_time_s)) if result.stable.any() else None,
    }
    if meta.source == "primitive":  # no mesh pipeline ran: take mass and size from the SDF
        meta.mass_kg = float(rig.mass_kg)
        meta.extent_m = [round(float(e), 6) for e in rig.extent_m]
    meta.save(obj_dir)
    return result


def load_stable_poses(obj_dir: Path) -> np.ndarray:
    return np.load(obj_dir / POSES)
