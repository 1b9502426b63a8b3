"""Drop tests in a small Drake plant: the A.1 stability filter and the A.2 stable goal poses.

One drop = random orientation and small xy offset above a rigid-hydroelastic table whose top
is z = 0, released at rest, simulated until the object has been still for `still_for_s` or
`settle_s` has passed. A drop that is not still by then (or left the table) is unstable; a
still drop's final pose is a stable resting pose. Both the filter and the goal poses come from
the same drops, as both papers' procedures are the same experiment.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from pydrake.geometry import AddContactMaterial, AddRigidHydroelasticProperties, Box, Convex, Mesh, ProximityProperties
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.common.eigen_geometry import Quaternion
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder


@dataclass(frozen=True)
class DropConfig:
    # SAP at 2 ms: measured here, the station's lagged 5 ms step leaves light (30-130 g) objects
    # chattering in 1-5 of 8 drops at a 1e7 Pa modulus, which would filter out shapes for a solver
    # artifact; SAP at 2 ms settled 8/8 on every object tried. `objects build` can switch back.
    time_step_s: float = 0.002
    contact_approximation: str = "sap"
    settle_s: float = 2.5  # unstable if not still by then (sim seconds)
    check_every_s: float = 0.05
    still_for_s: float = 0.5  # still = pose within the tolerances below over this window
    max_drift_m: float = 0.0005  # displacement, not velocity: contact chatter is not motion (1 mm/s)
    max_drift_rad: float = 0.01
    drop_clearance_m: tuple[float, float] = (0.005, 0.05)  # gap under the lowest possible point
    xy_jitter_m: float = 0.02
    table_half_m: float = 0.5
    table_mu: float = 0.5


@dataclass
class DropResult:
    poses: np.ndarray  # (N, 7) final [qw qx qy qz x y z] of every drop
    stable: np.ndarray  # (N,) bool
    settle_time_s: np.ndarray  # (N,) time at which stillness began (nan if never)
    extra: dict = field(default_factory=dict)

    @property
    def unstable_fraction(self) -> float:
        return float(1.0 - self.stable.mean()) if len(self.stable) else 1.0

    def stable_poses(self) -> np.ndarray:
        """Still drops' poses with xy moved to 0: the object resting on a table top at z = 0."""
        p = self.poses[self.stable].copy()
        p[:, 4:6] = 0.0
        return p


class SimulationDiverged(RuntimeError):
    """A drop whose simulation produced non-finite state: an unusable contact artifact."""


def random_quaternion(rng: np.random.Generator) -> np.ndarray:
    """Uniform on SO(3) (normalised 4D Gaussian), wxyz with qw >= 0."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


class DropRig:
    """Table + one object, built once and reset per drop (rebuilding diagrams leaks memory)."""

    def __init__(self, sdf_path: Path, cfg: DropConfig = DropConfig()):
        self.cfg = cfg
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlant(
            MultibodyPlantConfig(
                time_step=cfg.time_step_s,
                discrete_contact_approximation=cfg.contact_approximation,
                contact_model="hydroelastic_with_fallback",
            ),
            builder,
        )
        props = ProximityProperties()
        AddRigidHydroelasticProperties(0.01, props)
        AddContactMaterial(dissipation=3.0, friction=CoulombFriction(cfg.table_mu, cfg.table_mu), properties=props)
        h = cfg.table_half_m
        X_table = RigidTransform([0.0, 0.0, -0.05])
        plant.RegisterCollisionGeometry(plant.world_body(), X_table, Box(2 * h, 2 * h, 0.1), "table", props)
        instances = Parser(plant).AddModels(str(sdf_path))
        bodies = [plant.get_body(b) for i in instances for b in plant.GetBodyIndices(i)]
        if len(bodies) != 1:
            raise ValueError(f"{sdf_path}: expected one body, found {len(bodies)}")
        self.body = bodies[0]
        plant.Finalize()
        self.plant, self.scene_graph = plant, scene_graph
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.default_state = self.context.Clone()
        self.radius_m, self.extent_m = self._collision_bounds()
        self.mass_kg = float(self.body.default_mass())

    def _collision_bounds(self) -> tuple[float, np.ndarray]:
        """Largest distance from the body origin to a collision vertex (the drop clearance) and
        the axis-aligned extent of the collision geometry in the body frame."""
        inspector = self.scene_graph.model_inspector()
        all_pts = []
        for gid in self.plant.GetCollisionGeometriesForBody(self.body):
            shape = inspector.GetShape(gid)
            X = inspector.GetPoseInFrame(gid)
            if isinstance(shape, Box):
                s = np.array([shape.width(), shape.depth(), shape.height()]) / 2
                pts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * s
            elif isinstance(shape, (Convex, Mesh)):
                hull = shape.GetConvexHull()
                pts = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
            else:
                raise ValueError(f"unsupported collision shape {type(shape).__name__}")
            all_pts.append((X.rotation().matrix() @ pts.T).T + X.translation())
        pts = np.concatenate(all_pts)
        return float(np.linalg.norm(pts, axis=1).max()), pts.max(0) - pts.min(0)

    def _still(self, poses: list[RigidTransform]) -> bool:
        last = poses[-1]
        for X in poses[:-1]:
            d = X.InvertAndCompose(last)
            if np.linalg.norm(d.translation()) > self.cfg.max_drift_m:
                return False
            if d.rotation().ToAngleAxis().angle() > self.cfg.max_drift_rad:
                return False
        return True

    def _cannot_settle(self, history: list[RigidTransform], t: float) -> bool:
        """True when no stillness window ending by settle_s can pass any more.

        Every window still to come contains the poses checked since settle_s - still_for_s; a
        window passes only if all its poses are within the tolerances of its last one, so two of
        those poses more than twice the tolerance apart (triangle inequality) rule out every one.
        The drop's outcome is the same as running to settle_s; it is only known sooner.
        """
        cfg = self.cfg
        n_tail = int(round((t - (cfg.settle_s - cfg.still_for_s)) / cfg.check_every_s)) + 1
        if n_tail < 2:
            return False
        tail = history[-n_tail:]
        ref = tail[-1]
        for X in tail[:-1]:  # against the newest; d(a, b) > 2 tol for some pair implies this too
            d = X.InvertAndCompose(ref)
            if np.linalg.norm(d.translation()) > 2 * cfg.max_drift_m or d.rotation().ToAngleAxis().angle() > 2 * cfg.max_drift_rad:
                return True
        return False

    def _on_table(self, p: np.ndarray) -> bool:
        h = self.cfg.table_half_m
        return bool(abs(p[0]) < h and abs(p[1]) < h and p[2] > -0.01)

    def drop(self, q_wxyz: np.ndarray, xyz: np.ndarray) -> tuple[np.ndarray, bool, float]:
        cfg, plant, ctx = self.cfg, self.plant, self.plant_context
        self.context.SetTimeStateAndParametersFrom(self.default_state)
        q = np.asarray(q_wxyz, float)
        plant.SetFreeBodyPose(ctx, self.body, RigidTransform(Quaternion(q / np.linalg.norm(q)), np.asarray(xyz, float)))
        plant.SetFreeBodySpatialVelocity(ctx, self.body, SpatialVelocity(np.zeros(6)))
        self.simulator.Initialize()
        window = int(round(cfg.still_for_s / cfg.check_every_s))
        history: list[RigidTransform] = []
        t, still_since = 0.0, None
        while t < cfg.settle_s - 1e-9:
            t += cfg.check_every_s
            self.simulator.AdvanceTo(t)
            history.append(self.body.EvalPoseInWorld(ctx))
            if not self._on_table(history[-1].translation()):
                break  # off the table: it can only fall further, so the drop is unstable already
            if len(history) > window and self._still(history[-window - 1:]):
                still_since = t - cfg.still_for_s
                break
            if self._cannot_settle(history, t):
                break  # no window left before settle_s can be still: unstable, known now
        X = self.body.EvalPoseInWorld(ctx)
        p = X.translation()
        on_table = self._on_table(p)
        qw = X.rotation().ToQuaternion().wxyz()
        qw = qw if qw[0] >= 0 else -qw
        stable = still_since is not None and on_table
        return np.concatenate([qw, p]), bool(stable), float(still_since) if stable else float("nan")

    def run(self, n: int, seed: int, progress: Callable[[int], None] | None = None) -> DropResult:
        """`n` seeded drops in this process; `progress(1)` after each."""
        starts = drop_starts(n, seed, self.cfg, self.radius_m)
        rows = []
        for i, start in enumerate(starts):
            rows.append(self._drop_row(i, n, start))
            if progress:
                progress(1)
        return _result(rows)

    def _drop_row(self, i: int, n: int, start: np.ndarray) -> tuple[np.ndarray, bool, float]:
        try:
            return self.drop(start[:4], start[4:])
        except RuntimeError as err:  # Drake reports NaN poses as RuntimeError
            if "non-finite" not in str(err):
                raise
            raise SimulationDiverged(f"drop {i + 1}/{n} diverged (non-finite pose)") from None


def drop_starts(n: int, seed: int, cfg: DropConfig, radius_m: float) -> np.ndarray:
    """(n, 7) release poses [qw qx qy qz x y z]: the seeded draws, fixed before any drop runs, so
    the drops can be spread over processes and still give the same result."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        q = random_quaternion(rng)
        xy = rng.uniform(-cfg.xy_jitter_m, cfg.xy_jitter_m, 2)
        z = radius_m + rng.uniform(*cfg.drop_clearance_m)
        rows.append(np.r_[q, xy, z])
    return np.array(rows).reshape(-1, 7)


def _result(rows: list[tuple[np.ndarray, bool, float]]) -> DropResult:
    poses = np.array([r[0] for r in rows]).reshape(-1, 7)
    return DropResult(poses, np.array([r[1] for r in rows], bool), np.array([r[2] for r in rows], float))


_WORKER_RIGS: dict = {}  # per worker process: one rig per (sdf, config), built on its first drop


def _warm_worker() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import pydrake.multibody.plant  # noqa: F401 - the slow import, done while the parent works


def _worker_drop(job: tuple[str, DropConfig, int, int, np.ndarray]):
    sdf_path, cfg, i, n, start = job
    rig = _WORKER_RIGS.get((sdf_path, cfg))
    if rig is None:
        rig = _WORKER_RIGS[(sdf_path, cfg)] = DropRig(Path(sdf_path), cfg)
    try:
        return rig._drop_row(i, n, start)
    except SimulationDiverged as err:
        return err


def idle_cores(max_workers: int = 2) -> int:
    """Cores not busy right now (1-minute load average), at least 1 and at most `max_workers`.

    For `--workers auto`: on a shared machine extra drop processes pay only while cores are free
    (measured once at load 7 on 2 cores: two workers 70 s, one 40 s; at load 3, two were faster)."""
    n = os.cpu_count() or 1
    return max(1, min(max_workers, n, int(n - os.getloadavg()[0] + 0.5)))


class DropPool:
    """Worker processes for drop tests. Start it early: the workers' Drake import (seconds each)
    then overlaps the mesh repair and decomposition. Spawned, so no Drake state is forked."""

    def __init__(self, workers: int):
        self.workers = int(workers)
        self._pool = mp.get_context("spawn").Pool(self.workers, initializer=_warm_worker)

    def imap(self, jobs: list):
        return self._pool.imap(_worker_drop, jobs, chunksize=1)

    def __enter__(self) -> "DropPool":
        return self

    def __exit__(self, *exc) -> None:
        self._pool.terminate()
        self._pool.join()


def run_drops(sdf_path: Path, n: int, seed: int, cfg: DropConfig = DropConfig(), workers: int = 1,
              progress: Callable[[int], None] | None = None, rig: "DropRig | None" = None,
              pool: DropPool | None = None) -> DropResult:
    """`n` seeded drops, spread over `pool` (or `workers` new processes); the same result for any
    number of processes, since every release pose is drawn before the first drop.

    Drops are independent, so they parallelise perfectly; batching several drop bodies into one
    plant does not pay here (measured on a 12-piece object: 4 bodies cost 1.2x, 16 bodies 1.9x the
    wall time per body and simulated second of one body alone).
    """
    if n < 1:
        raise ValueError(f"the number of drops must be >= 1, got {n}")
    rig = rig or DropRig(sdf_path, cfg)
    if pool is None and workers > 1 and n > 1:
        with DropPool(min(workers, n)) as own:
            return run_drops(sdf_path, n, seed, cfg, progress=progress, rig=rig, pool=own)
    if pool is None:
        return rig.run(n, seed, progress)
    starts = drop_starts(n, seed, cfg, rig.radius_m)
    rows = []
    for row in pool.imap([(str(sdf_path), cfg, i, n, s) for i, s in enumerate(starts)]):
        if isinstance(row, SimulationDiverged):
            raise row
        rows.append(row)
        if progress:
            progress(1)
    return _result(rows)


def drop_tests(sdf_path: Path, n: int, seed: int, cfg: DropConfig = DropConfig(), workers: int = 1) -> DropResult:
    return run_drops(sdf_path, n, seed, cfg, workers)
