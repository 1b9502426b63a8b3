"""How often a random primitive tips the object over, in Drake and in the MuJoCo twin, on the same seeds.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/bench_tipping.py [--variant single-6d] [--primitives 160]
        [--drake-time-step 0.01] [--twin KEY=VALUE ...] [--out DIR]

Episode e resets every env with seed `--seed + e` (the same object, initial pose and goal) and
runs `--steps` random pushes drawn from `default_rng([seed, 7])`: a uniform number that picks an
object point of each engine's own cloud (the same number in both) and a uniform motion in
[-1, 1]^3, as `crosscheck --policy random` does. Two measurements:

* own cloud: each engine executes the command drawn from its own observation (what a policy acting
  in that engine does; some pre-contact poses collide in one engine and not the other), the share
  of executed pushes that tip the object by >= --tip-deg, with its 95% Wilson interval;
* paired: each Drake command (contact point, normal, motion) is also executed in a third env, the
  twin with the object put at rest at Drake's pre-step pose, so both engines push the very same
  way from the same pose; tipped in both / Drake only / twin only /
  neither with the exact McNemar p-value.

Tilt = the angle between the world's up direction seen in the object's frame before and after the
push (how far the object turned over; yaw about the vertical does not count), also its peak during
the push. `--twin solref=0.004,1 impratio=10` sets TwinPhysics fields; `--drake-time-step 0.002`
gives the Drake reference step. Pinned to one core; report the load average beside the figures.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from benchlib import pin_to_one_core  # noqa: E402

ENGINES = ("drake", "mujoco")


def tilt_deg(R0: np.ndarray, R1: np.ndarray) -> float:
    from hacman_drake.poses import turn_over_deg

    return turn_over_deg(R0, R1)


def parse_twin_physics(items: list[str]):
    """`KEY=VALUE` pairs as a TwinPhysics (tuples as comma lists, bools as true/false)."""
    from hacman_drake.twin.mjcf import TwinPhysics

    base = TwinPhysics()
    kwargs = {}
    for item in items:
        key, _, text = item.partition("=")
        current = getattr(base, key)  # AttributeError names an unknown field
        if "," in text:
            kwargs[key] = tuple(float(x) for x in text.split(","))
        elif isinstance(current, bool):
            kwargs[key] = text.lower() in ("1", "true", "yes")
        elif isinstance(current, int):
            kwargs[key] = int(text)
        elif isinstance(current, str):
            kwargs[key] = text
        else:
            kwargs[key] = None if text.lower() == "none" else float(text)
    return dc.replace(base, **kwargs)


class PeakTilt:
    """Wraps a world's advance_to so it runs in control periods and records the peak tilt."""

    def __init__(self, world):
        self.world, self._advance = world, world.advance_to
        self.period = world.executor.config.update_period
        self.R0 = world.object_pose()[:3, :3]
        self.peak = 0.0
        world.advance_to = self

    def __call__(self, t: float) -> None:
        while self.world.time < t - 1e-9:
            self._advance(min(t, self.world.time + self.period))
            self.peak = max(self.peak, tilt_deg(self.R0, self.world.object_pose()[:3, :3]))

    def detach(self) -> None:
        del self.world.advance_to  # back to the class's method


def make_envs(variant: str, seed: int, drake_time_step: float | None, twin_physics, engines=ENGINES) -> dict:
    from hacman_drake.envs import make_env
    from hacman_drake.twin.backend import MujocoBackend

    envs = {}
    for engine in engines:
        env = make_env(variant, seed=seed, engine=engine)
        e = env.unwrapped
        if engine == "drake" and drake_time_step is not None:
            e.scenario.plant_config.time_step = drake_time_step
            from hacman_drake.envs.drake_backend import DrakeBackend

            e.backend = DrakeBackend(e.scenario, e.config.perception, e.config.primitive, e.config.reset_settle)
        if engine == "mujoco":
            e.backend = MujocoBackend(e.scenario, e.config.perception, e.config.primitive, e.config.reset_settle, twin_physics)
        envs[engine] = env
    return envs


def _object_point(obs: dict, u: float) -> int:
    idx = np.flatnonzero((obs["object_mask"] > 0.5) & (obs["valid"] > 0.5))
    return int(idx[min(int(u * len(idx)), len(idx) - 1)])


def axis_turn_deg(R0: np.ndarray, R1: np.ndarray) -> float:
    """The angle the object's own z axis turned through in the world (`hacman-drake run`'s tilt):
    equal to the tilt for an object resting on its base, but a yaw of an object lying on its side counts too."""
    return float(np.degrees(np.arccos(np.clip(R0[:, 2] @ R1[:, 2], -1.0, 1.0))))


def _record(executed: bool, R0: np.ndarray, R1: np.ndarray, peak: float, cmd) -> dict:
    return dict(executed=bool(executed), tilt=tilt_deg(R0, R1), axis_turn=axis_turn_deg(R0, R1), peak=peak, contact=np.asarray(cmd.contact_W).tolist(),
                normal=np.asarray(cmd.normal_W).tolist(), motion=np.asarray(cmd.motion).tolist())


def step_own(env, obs: dict, u: float, motion: np.ndarray):
    """One env step at the u-th object point of the engine's own cloud; the record and the step's results."""
    from hacman_drake.control.primitive import PrimitiveCommand

    e = env.unwrapped
    k = _object_point(obs, u)
    cmd = PrimitiveCommand(0, obs["points"][k].astype(float), obs["normals"][k].astype(float), motion.astype(float))
    R0 = e.object_pose()[:3, :3]
    monitor = PeakTilt(e.backend.world)
    try:
        obs, _, terminated, truncated, info = env.step({"point": k, "motion": motion.astype(np.float32)})
    finally:
        monitor.detach()
    return _record(info["action_executed"], R0, e.object_pose()[:3, :3], monitor.peak, cmd), obs, terminated or truncated


def push_at(env, X_WO: np.ndarray, cmd) -> dict:
    """`cmd` executed straight by the env's backend with the object put at rest at X_WO first."""
    backend = env.unwrapped.backend
    backend.set_object_pose(X_WO)
    monitor = PeakTilt(backend.world)
    try:
        out = backend.execute(cmd)
    finally:
        monitor.detach()
    return _record(out.executed, X_WO[:3, :3], backend.object_pose()[:3, :3], monitor.peak, cmd)


def run(args) -> dict:
    from hacman_drake.control.primitive import PrimitiveCommand

    twin = parse_twin_physics(args.twin)
    envs = make_envs(args.variant, args.seed, args.drake_time_step, twin)
    paired_env = make_envs(args.variant, args.seed, None, twin, engines=("mujoco",))["mujoco"]
    trials = []
    t0 = time.perf_counter()
    episodes = -(-args.primitives // args.steps)
    try:
        for ep in range(episodes):
            seed = args.seed + ep
            rng = np.random.default_rng([seed, 7])
            obs = {engine: env.reset(seed=seed)[0] for engine, env in envs.items()}
            paired_env.reset(seed=seed)
            live = {engine: True for engine in envs}
            for k in range(min(args.steps, args.primitives - ep * args.steps)):
                u, motion = float(rng.uniform()), rng.uniform(-1, 1, 3)
                row = {"seed": seed, "step": k}
                X_pre = envs["drake"].unwrapped.object_pose()
                for engine, env in envs.items():
                    if live[engine]:
                        row[engine], obs[engine], done = step_own(env, obs[engine], u, motion)
                        live[engine] = not done
                if "drake" in row:
                    d = row["drake"]
                    cmd = PrimitiveCommand(ep * 1000 + k + 1, np.array(d["contact"]), np.array(d["normal"]), np.array(d["motion"]))
                    row["paired_mujoco"] = push_at(paired_env, X_pre, cmd)
                trials.append(row)
                if args.verbose and "drake" in row:
                    d, p = row["drake"], row["paired_mujoco"]
                    print(f"seed {seed} step {k}: drake {d['tilt']:5.1f} (peak {d['peak']:5.1f}) | twin paired {p['tilt']:5.1f} "
                          f"(peak {p['peak']:5.1f}) n={np.round(d['normal'], 2)} a={np.round(d['motion'], 2)} z={d['contact'][2]:.3f}",
                          flush=True)
                if not any(live.values()):
                    break
    finally:
        for env in (*envs.values(), paired_env):
            env.close()
    return {"trials": trials, "wall_s": time.perf_counter() - t0}


MEASURES = {
    "tilt": "turned over (final tilt of the up direction)",
    "peak": "peak tilt during the push (threshold --peak-deg)",
    "axis_turn": "object z axis turned (hacman-drake run's tilt)",
}
RUNS = {"drake": "Drake, own cloud", "mujoco": "twin, own cloud", "paired_mujoco": "twin, Drake's commands"}


def summarize(trials: list[dict], tip_deg: float, peak_deg: float = 20.0) -> dict:
    """Per measure: the share of executed pushes at or over `tip_deg` per run, and the paired counts."""
    from hacman_drake.task.summary import paired_counts, wilson_interval

    out = {}
    for measure in MEASURES:
        threshold = peak_deg if measure == "peak" else tip_deg
        m_out = {}
        for key in RUNS:
            ex = [t[key] for t in trials if key in t and t[key]["executed"]]
            k = sum(r[measure] >= threshold for r in ex)
            m_out[key] = dict(executed=len(ex), tipped=k, share=k / max(len(ex), 1), ci95=wilson_interval(k, len(ex)))
        both_ex = [t for t in trials if "drake" in t and t["drake"]["executed"] and t["paired_mujoco"]["executed"]]
        c = paired_counts([t["drake"][measure] >= threshold for t in both_ex],
                          [t["paired_mujoco"][measure] >= threshold for t in both_ex])
        pair = dict(n=len(both_ex), both=c["both"], drake_only=c["a_only"], twin_only=c["b_only"], neither=c["neither"],
                    mcnemar_p=c["mcnemar_p"])
        m_out["paired"] = pair
        out[measure] = m_out
    return out


def report(summary: dict, tip_deg: float, peak_deg: float = 20.0) -> str:
    lines = []
    for measure, title in MEASURES.items():
        lines.append(f"{title} >= {peak_deg if measure == 'peak' else tip_deg:.0f} deg, share of executed pushes (95% Wilson):")
        for key, name in RUNS.items():
            s = summary[measure][key]
            lines.append(f"  {name:24s} {s['tipped']:3d}/{s['executed']:3d} = {100 * s['share']:4.1f}% "
                         f"[{100 * s['ci95'][0]:.1f}, {100 * s['ci95'][1]:.1f}]")
        p = summary[measure]["paired"]
        lines.append(f"  paired (same command from the same pose, executed in both: {p['n']}): both {p['both']}, Drake only "
                     f"{p['drake_only']}, twin only {p['twin_only']}, neither {p['neither']}; exact McNemar p = {p['mcnemar_p']:.3g}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", default="single-6d")
    ap.add_argument("--primitives", type=int, default=160)
    ap.add_argument("--steps", type=int, default=10, help="random pushes per episode (1: every push from a reset pose)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tip-deg", type=float, default=60.0)
    ap.add_argument("--peak-deg", type=float, default=20.0, help="threshold of the peak-tilt measure (rocking)")
    ap.add_argument("--drake-time-step", type=float, default=None, help="Drake plant step (default: the scenario's 10 ms)")
    ap.add_argument("--twin", nargs="*", default=[], metavar="KEY=VALUE", help="TwinPhysics overrides")
    ap.add_argument("--out", type=Path, default=None, help="write trials.json and summary.json here")
    ap.add_argument("--verbose", action="store_true")
    args = ap.parse_args()
    pin_to_one_core()
    load0 = os.getloadavg()[0]
    res = run(args)
    summary = summarize(res["trials"], args.tip_deg, args.peak_deg)
    print(report(summary, args.tip_deg, args.peak_deg))
    print(f"{args.primitives} trials in {res['wall_s']:.0f} s; load average {load0:.2f} at start, {os.getloadavg()[0]:.2f} at end")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "trials.json").write_text(json.dumps(res["trials"], indent=1))
        (args.out / "summary.json").write_text(json.dumps({"args": vars(args) | {"out": str(args.out)}, **summary}, indent=1))


if __name__ == "__main__":
    main()
