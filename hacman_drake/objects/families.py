"""Procedural object families: each samples one instance's proportions from a seeded RNG.

Shapes are built with manifold3d CSG (exact booleans, always closed manifolds) and returned
as trimesh meshes in arbitrary units; the mesh pipeline scales them to 10 cm afterwards.
Proportions are sampled widely on purpose: the A.1 filters (flat, unstable) then decide.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import manifold3d as mf
import numpy as np
import trimesh

from hacman_drake.objects.mesh_pipeline import from_manifold

SEG = 28  # circular segments: enough to look round, few enough to stay light
HOLLOW_SEG = 16  # thin walls decompose into about one convex piece per facet group: keep them few


def _box(x: float, y: float, z: float, at=(0.0, 0.0, 0.0)) -> mf.Manifold:
    return mf.Manifold.cube([x, y, z], center=True).translate(list(at))


def _cyl(h: float, r: float, r_top: float | None = None, at=(0.0, 0.0, 0.0), seg: int = SEG) -> mf.Manifold:
    r_top = r if r_top is None else r_top
    return mf.Manifold.cylinder(h, r, r_top, seg, True).translate(list(at))


def _revolve(profile: list[tuple[float, float]], seg: int = SEG) -> mf.Manifold:
    """Solid of revolution about z from an (r, z) polygon, counter-clockwise."""
    return mf.Manifold.revolve(mf.CrossSection([np.asarray(profile, float)]), seg)


def box(rng: np.random.Generator) -> mf.Manifold:
    return _box(1.0, rng.uniform(0.55, 1.0), rng.uniform(0.4, 1.0))


def cylinder(rng: np.random.Generator) -> mf.Manifold:
    r = 0.5
    return _cyl(rng.uniform(0.55, 2.6), r)


def can(rng: np.random.Generator) -> mf.Manifold:
    """Cylinder whose body is waisted between two rims, like a food can."""
    r, h = 0.5, rng.uniform(1.1, 1.9)
    rim, waist = 0.07 * h, rng.uniform(0.9, 0.95) * r
    body = _cyl(h - 2 * rim, waist)
    top = _cyl(rim, r, at=(0, 0, h / 2 - rim / 2))
    bot = _cyl(rim, r, at=(0, 0, -h / 2 + rim / 2))
    return body + top + bot


def bottle(rng: np.random.Generator) -> mf.Manifold:
    r = 0.5
    hb = rng.uniform(1.2, 2.0)  # body height
    hs = rng.uniform(0.25, 0.5)  # shoulder
    rn = rng.uniform(0.22, 0.4) * r  # neck radius
    hn = rng.uniform(0.3, 0.7)
    cap = 0.12
    prof = [(0, 0), (r, 0), (r, hb), (rn, hb + hs), (rn, hb + hs + hn), (rn * 1.15, hb + hs + hn),
            (rn * 1.15, hb + hs + hn + cap), (0, hb + hs + hn + cap)]
    return _revolve(prof)


def mug(rng: np.random.Generator) -> mf.Manifold:
    r, h = 0.5, rng.uniform(0.8, 1.3)
    wall, floor = rng.uniform(0.11, 0.16), 0.12
    cup = _cyl(h, r, seg=HOLLOW_SEG) - _cyl(h, r - wall, at=(0, 0, floor), seg=HOLLOW_SEG)
    hr = rng.uniform(0.22, 0.33) * h  # handle loop radius
    t = rng.uniform(0.07, 0.11)  # handle bar half thickness
    loop = (_box(2 * hr + 2 * t, 2 * t, 2 * hr + 2 * t) - _box(2 * hr - 2 * t, 4 * t, 2 * hr - 2 * t))
    handle = loop.translate([r - wall / 2 + hr, 0, 0]) - _cyl(h, r - wall / 2, seg=HOLLOW_SEG)
    return cup + handle


def bowl(rng: np.random.Generator) -> mf.Manifold:
    rt = 0.5
    rb = rng.uniform(0.5, 0.72) * rt
    h = rng.uniform(0.68, 0.95) * 2 * rt
    w = rng.uniform(0.1, 0.14)
    prof = [(0, 0), (rb, 0), (rt, h), (rt - w, h), (rb - w, w), (0, w)]
    return _revolve(prof, HOLLOW_SEG)


def frustum(rng: np.random.Generator) -> mf.Manifold:
    r = 0.5
    return _cyl(rng.uniform(0.7, 2.0), r, rng.uniform(0.05, 0.7) * r)


def l_hook(rng: np.random.Generator) -> mf.Manifold:
    """An L (foot + upright), sometimes with a hook lip at the top of the upright."""
    H = 1.0
    s = rng.uniform(0.18, 0.3)  # bar thickness
    d = rng.uniform(0.4, 0.7)  # depth
    L = rng.uniform(0.5, 0.85)  # foot length
    upright = _box(s, d, H, at=(-L / 2 + s / 2, 0, 0))
    foot = _box(L, d, s, at=(0, 0, -H / 2 + s / 2))
    shape = upright + foot
    if rng.uniform() < 0.5:
        lip = rng.uniform(0.2, 0.35)
        shape = shape + _box(lip, d, s, at=(-L / 2 + s + lip / 2 - 1e-3, 0, H / 2 - s / 2))
    return shape


def arch(rng: np.random.Generator) -> mf.Manifold:
    W, D, H = 1.0, rng.uniform(0.45, 0.8), rng.uniform(0.5, 0.85)
    r = rng.uniform(0.25, 0.36) * W
    block = _box(W, D, H)
    tunnel = _cyl(2 * D, r).rotate([90, 0, 0]).translate([0, 0, -H / 2])
    if rng.uniform() < 0.5:  # square-topped bridge opening instead of a round arch
        tunnel = _box(2 * r, 2 * D, 2 * r, at=(0, 0, -H / 2))
    return block - tunnel


def notched_block(rng: np.random.Generator) -> mf.Manifold:
    W, D, H = 1.0, rng.uniform(0.55, 0.9), rng.uniform(0.5, 0.9)
    block = _box(W, D, H)
    n = int(rng.integers(1, 4))
    for _ in range(n):
        nx, nz = rng.uniform(0.2, 0.35) * W, rng.uniform(0.25, 0.45) * H
        x = rng.choice([-1, 1]) * (W / 2 - nx / 2 + 1e-3) * rng.uniform(0.0, 1.0)
        block = block - _box(nx, 2 * D, nz, at=(x, 0, H / 2 - nz / 2 + 1e-3))
        if rng.uniform() < 0.5:
            block = block.rotate([0, 0, 90 * rng.integers(1, 4)])
    return block


def pipe(rng: np.random.Generator) -> mf.Manifold:
    """A thick ring / pipe section: an annular cylinder."""
    R = 0.5
    ri = rng.uniform(0.5, 0.72) * R
    h = rng.uniform(0.68, 1.6) * 2 * R
    return _cyl(h, R, seg=HOLLOW_SEG) - _cyl(2 * h, ri, seg=HOLLOW_SEG)


def prism(rng: np.random.Generator) -> mf.Manifold:
    n = int(rng.choice([3, 5, 6, 8]))
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False) + np.pi / 2
    poly = 0.5 * np.stack([np.cos(ang), np.sin(ang)], 1)
    h = rng.uniform(0.6, 2.2)
    return mf.Manifold.extrude(mf.CrossSection([poly]), h).translate([0, 0, -h / 2])


def t_shape(rng: np.random.Generator) -> mf.Manifold:
    """A T or a cross made of two square-section bars."""
    L, s = 1.0, rng.uniform(0.25, 0.4)
    d = rng.uniform(0.4, 0.65)
    stem = rng.uniform(0.6, 1.0)
    bar = _box(L, d, s, at=(0, 0, 0))
    if rng.uniform() < 0.5:  # T
        post = _box(s, d, stem, at=(0, 0, -stem / 2))
    else:  # plus
        post = _box(s, d, stem, at=(0, 0, 0))
    return bar + post


def dumbbell(rng: np.random.Generator) -> mf.Manifold:
    L = 1.0
    r = rng.uniform(0.16, 0.26)
    le = rng.uniform(0.15, 0.25)  # end cap length
    rb = rng.uniform(0.35, 0.6) * r
    ends = _cyl(le, r, at=(0, 0, L / 2 - le / 2)) + _cyl(le, r, at=(0, 0, -L / 2 + le / 2))
    return ends + _cyl(L - le, rb)


def steps(rng: np.random.Generator) -> mf.Manifold:
    """A staircase block: 2 or 3 stacked steps."""
    n = int(rng.integers(2, 4))
    W, D = 1.0, rng.uniform(0.45, 0.8)
    h = rng.uniform(0.5, 0.9) / n
    parts = [_box(W * (n - i) / n, D, h, at=(-W / 2 + W * (n - i) / n / 2, 0, i * h)) for i in range(n)]
    shape = parts[0]
    for p in parts[1:]:
        shape = shape + p.translate([0, 0, -1e-3])
    return shape


@dataclass(frozen=True)
class Family:
    make: Callable[[np.random.Generator], mf.Manifold]
    cylindrical: bool  # rotationally symmetric about one axis (the paper's cylindrical subset)


FAMILIES: dict[str, Family] = {
    "box": Family(box, False),
    "cylinder": Family(cylinder, True),
    "can": Family(can, True),
    "bottle": Family(bottle, True),
    "mug": Family(mug, False),
    "bowl": Family(bowl, True),
    "frustum": Family(frustum, True),
    "l_hook": Family(l_hook, False),
    "arch": Family(arch, False),
    "notched_block": Family(notched_block, False),
    "pipe": Family(pipe, True),
    "prism": Family(prism, False),
    "t_shape": Family(t_shape, False),
    "dumbbell": Family(dumbbell, True),
    "steps": Family(steps, False),
}


def generate(category: str, seed: int) -> trimesh.Trimesh:
    """One instance of a family; same (category, seed) gives the same mesh."""
    m = FAMILIES[category].make(np.random.default_rng(seed))
    if m.status() != mf.Error.NoError or m.is_empty():
        raise RuntimeError(f"{category} seed {seed}: CSG failed ({m.status().name})")
    return from_manifold(m)
