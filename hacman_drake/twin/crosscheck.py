"""The sim-to-sim cross-check: the same episodes in Drake and in the MuJoCo twin.

For each episode seed both envs draw the same object, initial pose and goal (the env's own
sampler, same seed). Then:

* closed loop: the policy acts on each engine's own observations; success and final goal
  distance per engine, with 95% intervals (Wilson for rates, Student t for means), paired by seed
  (exact McNemar); for 6D variants also how often a push turned the object over (>= 60 deg) and
  the success on the episodes whose goal needs the object turned over (a flip or a tip);
* open loop: one engine's recorded actions are replayed in the other, in three ways: the
  *command* (contact point, normal and motion actually executed, straight to the backend), the
  *action* (point index + motion, through the env, so the index picks a point of the
  replaying engine's own cloud), both compounding over the episode, and *resync*: before each
  command the replaying engine's object is put at the recording engine's pre-step pose (at
  rest), so the divergence is one push's model error without the history. After each step the
  object poses are compared: translation (cm) and rotation (deg) divergence.
"""

from __future__ import annotations

import csv
import dataclasses as dc
from pathlib import Path
from typing import Callable

import numpy as np

from hacman_drake.control.primitive import PrimitiveCommand
from hacman_drake.policy.decision import Decision, Policy
from hacman_drake.envs import variant_object_set
from hacman_drake.poses import GOAL_TURN_DEG, pose_error, turn_over_deg
from hacman_drake.task.summary import mcnemar_exact, mean_interval, paired_counts, summarize, wilson_interval  # noqa: F401 (re-exported for reports)

ENGINES = ("drake", "mujoco")
REPLAY_MODES = ("command", "resync", "action")
TURN_OVER_DEG = 60.0  # a push that turns the object over by this much tipped or flipped it


@dc.dataclass
class CrosscheckConfig:
    variant: str | None = None  # None: the checkpoint's variant, else single-planar
    object_set: str | None = None  # None: the set the variant trains on
    episodes: int = 20
    seed: int = 0
    policy: str = "scripted"  # scripted | random | checkpoint
    checkpoint: str | None = None
    observation: tuple[str, ...] = ()  # "KEY=VALUE" observation overrides of the checkpoint (eval --set)
    env_overrides: dict = dc.field(default_factory=dict)  # make_env overrides, e.g. scene_objects=5
    replays: bool = True  # False: closed loop only (no open-loop replays; ~4x cheaper)
    replay_modes: tuple[str, ...] = REPLAY_MODES

    def __post_init__(self) -> None:
        if self.variant is None:
            from hacman_drake.learning.checkpoint import checkpoint_variant  # torch only when asked

            self.variant = (checkpoint_variant(self.checkpoint) if self.checkpoint else None) or "single-planar"
        unknown = set(self.replay_modes) - set(REPLAY_MODES)
        if unknown:
            raise ValueError(f"replay modes {sorted(unknown)} unknown; known: {', '.join(REPLAY_MODES)}")
        if self.object_set is None:
            self.object_set = variant_object_set(self.variant)


@dc.dataclass
class Step:
    point: int
    motion: np.ndarray
    contact: np.ndarray
    normal: np.ndarray
    executed: bool
    X_WO: np.ndarray
    goal_distance: float
    turn_over_deg: float = 0.0  # how far this push turned the object over
    X_WS: list = dc.field(default_factory=list)  # the scene objects' poses after the step (clutter)


@dc.dataclass
class Episode:
    engine: str
    seed: int
    object_name: str
    X_WO0: np.ndarray
    X_WG: np.ndarray
    steps: list[Step]
    success: bool
    final_goal_distance: float
    failure: str
    X_WS0: list = dc.field(default_factory=list)  # the scene objects' initial poses (clutter)

    @property
    def goal_turn_deg(self) -> float:
        """How far the goal is turned over from the start (0 planar; ~90 or ~180 for a tip or flip)."""
        return turn_over_deg(self.X_WO0[:3, :3], self.X_WG[:3, :3])

    @property
    def max_turn_over_deg(self) -> float:
        return max((s.turn_over_deg for s in self.steps), default=0.0)


@dc.dataclass
class ReplayStep:
    episode_seed: int
    source: str  # engine that recorded the actions
    mode: str  # command | action | resync
    step: int
    translation_cm: float
    rotation_deg: float
    executed_source: bool
    executed_replay: bool
    substituted: bool  # action mode: the index was not an object point in the replaying cloud
    # resync mode: how far the push turned the object over in the recording engine and in the
    # replaying one, from the same pre-step pose (NaN in the other modes, whose start poses differ)
    turn_over_source_deg: float = float("nan")
    turn_over_replay_deg: float = float("nan")


def paired_outcomes(result: "CrosscheckResult") -> dict:
    """Per seed, success in both / Drake only / twin only / neither, and the McNemar p-value."""
    d = {e.seed: e.success for e in result.episodes["drake"]}
    m = {e.seed: e.success for e in result.episodes["mujoco"]}
    seeds = sorted(set(d) & set(m))
    c = paired_counts([d[s] for s in seeds], [m[s] for s in seeds])
    out = dict(both=c["both"], drake_only=c["a_only"], mujoco_only=c["b_only"], neither=c["neither"],
               mcnemar_p=c["mcnemar_p"])
    dist = np.array([[e.final_goal_distance for e in result.episodes[k]] for k in ENGINES]) * 100.0
    out["dist_diff_cm"] = mean_interval(dist[1] - dist[0])  # twin minus Drake, paired by seed
    return out


def pose_divergence(Xa: np.ndarray, Xb: np.ndarray) -> tuple[float, float]:
    """(translation in cm, rotation angle in degrees) between two 4x4 poses."""
    dt, dr = pose_error(Xa, Xb)
    return 100.0 * dt, dr


class RandomPushPolicy:
    """A seeded random object point and a uniform motion in [-1, 1]^3: long episodes whose
    open-loop replays show how divergence grows over many pushes (the scripted policy is done in ~2)."""

    def __init__(self, seed: int = 0):
        self.reset(seed)

    def reset(self, seed: int) -> None:
        self._rng = np.random.default_rng([seed, 7])

    def decide(self, obs: dict) -> Decision:
        idx = np.flatnonzero((obs["object_mask"] > 0.5) & (obs["valid"] > 0.5))
        return Decision({"point": int(self._rng.choice(idx)), "motion": self._rng.uniform(-1, 1, 3).astype(np.float32)})


def make_policy(config: CrosscheckConfig) -> Policy:
    if config.policy == "random":
        return RandomPushPolicy(config.seed)
    if config.policy == "scripted":
        from hacman_drake.policy.scripted import ScriptedPolicy

        return ScriptedPolicy()
    if config.policy == "checkpoint":
        if not config.checkpoint:
            raise ValueError("--policy checkpoint needs --checkpoint PATH")
        try:
            from hacman_drake.policy.checkpoint_policy import load_greedy_policy
        except ImportError as err:
            raise RuntimeError(f"checkpoint policies are not available in this build: {err}") from err
        policy = load_greedy_policy(config.checkpoint, observation=config.observation)
        if getattr(policy, "mode", "point") != "point":  # a baseline's action mode: the envs here take points
            raise ValueError(f"{config.checkpoint} is a baseline (action mode {policy.mode!r}); the cross-check "
                             "compares contact-point policies")
        return policy
    raise ValueError(f"unknown policy {config.policy!r}; choose scripted, random or checkpoint")


def make_envs(config: CrosscheckConfig) -> dict:
    from hacman_drake.envs import make_env

    return {e: make_env(config.variant, seed=config.seed, engine=e, object_set=config.object_set, **config.env_overrides)
            for e in ENGINES}


def run_closed_loop(env, engine: str, seed: int, policy: Policy) -> Episode:
    if hasattr(policy, "reset"):  # seeded per episode, so both engines draw the same stream
        policy.reset(seed)
    obs, info = env.reset(seed=seed)
    e = env.unwrapped
    X0, XG, XS0 = e.object_pose(), e.goal_pose, e.scene_object_poses()
    steps: list[Step] = []
    success, failure, dist = bool(info["success"]), "", float(info["goal_distance"])
    done = success
    while not done:
        action = policy.decide(obs).action
        idx = int(action["point"])
        contact, normal = obs["points"][idx].astype(float).copy(), obs["normals"][idx].astype(float).copy()
        R_before = e.object_pose()[:3, :3]
        obs, _, terminated, truncated, info = env.step(action)
        dist = float(info["goal_distance"])
        X = e.object_pose()
        steps.append(Step(idx, np.asarray(action["motion"], float).copy(), contact, normal, bool(info["action_executed"]), X, dist,
                          turn_over_deg=turn_over_deg(R_before, X[:3, :3]), X_WS=e.scene_object_poses()))
        success, failure = bool(info["success"]), info["failure"]
        done = terminated or truncated
    return Episode(engine, seed, info["object_name"], X0, XG, steps, success, dist, failure, XS0)


def _nearest_object_point(obs: dict, p: np.ndarray) -> int:
    idx = np.flatnonzero((obs["object_mask"] > 0.5) & (obs["valid"] > 0.5))
    return int(idx[np.argmin(np.linalg.norm(obs["points"][idx] - p, axis=1))])


def replay(env, source: Episode, mode: str) -> list[ReplayStep]:
    """Replay `source`'s steps in `env` (the other engine) from the same seed; compare poses."""
    obs, _ = env.reset(seed=source.seed)
    backend = env.unwrapped.backend
    out = []
    for k, s in enumerate(source.steps):
        substituted = False
        X_before = source.X_WO0 if k == 0 else source.steps[k - 1].X_WO
        if mode in ("command", "resync"):
            if mode == "resync":
                backend.set_object_pose(X_before)  # at rest
                scene = source.X_WS0 if k == 0 else source.steps[k - 1].X_WS
                if scene:  # the clutter too
                    backend.world.set_scene_object_poses(scene)
            outcome = backend.execute(PrimitiveCommand(k + 1, s.contact, s.normal, s.motion))
            executed = outcome.executed
        else:
            idx = s.point
            ok = idx < len(obs["object_mask"]) and obs["object_mask"][idx] > 0.5 and obs["valid"][idx] > 0.5
            if not ok:
                idx, substituted = _nearest_object_point(obs, s.contact), True
            obs, _, terminated, truncated, info = env.step({"point": idx, "motion": s.motion.astype(np.float32)})
            executed = bool(info["action_executed"])
        X_after = env.unwrapped.object_pose()
        dt, dr = pose_divergence(s.X_WO, X_after)
        turns = (s.turn_over_deg, turn_over_deg(X_before[:3, :3], X_after[:3, :3])) if mode == "resync" else ()
        out.append(ReplayStep(source.seed, source.engine, mode, k + 1, dt, dr, s.executed, executed, substituted, *turns))
        if mode == "action" and (terminated or truncated) and k + 1 < len(source.steps):
            break  # the replaying env ended the episode (left the bin, lost sight of the object)
    return out


@dc.dataclass
class CrosscheckResult:
    config: CrosscheckConfig
    episodes: dict[str, list[Episode]]
    replays: list[ReplayStep]


def run_crosscheck(config: CrosscheckConfig, log: Callable[[str], None] = print) -> CrosscheckResult:
    policy = make_policy(config)
    envs = make_envs(config)
    episodes: dict[str, list[Episode]] = {e: [] for e in ENGINES}
    replays: list[ReplayStep] = []
    try:
        for i in range(config.episodes):
            seed = config.seed + i
            for engine in ENGINES:
                episodes[engine].append(run_closed_loop(envs[engine], engine, seed, policy))
            for src, dst in (("drake", "mujoco"), ("mujoco", "drake")) if config.replays else ():
                for mode in config.replay_modes:
                    replays += replay(envs[dst], episodes[src][-1], mode)
            d, m = episodes["drake"][-1], episodes["mujoco"][-1]
            log(
                f"episode {i + 1}/{config.episodes} seed {seed}: drake {'ok' if d.success else 'fail'} "
                f"{len(d.steps)} steps {d.final_goal_distance * 100:.1f} cm | mujoco {'ok' if m.success else 'fail'} "
                f"{len(m.steps)} steps {m.final_goal_distance * 100:.1f} cm"
            )
    finally:
        for env in envs.values():
            env.close()
    return CrosscheckResult(config, episodes, replays)


# -- reports -----------------------------------------------------------------------------------------
def closed_loop_rows(result: CrosscheckResult) -> list[dict]:
    rows = []
    for engine, eps in result.episodes.items():
        stats = summarize([{"success": e.success, "goal_distance": e.final_goal_distance} for e in eps])
        n, k, (lo, hi) = stats["episodes"], stats["successes"], stats["ci95"]
        dist = np.array([e.final_goal_distance for e in eps]) * 100.0
        m, mlo, mhi = mean_interval(dist)
        steps = mean_interval(np.array([len(e.steps) for e in eps], float))
        rows.append(dict(engine=engine, episodes=n, successes=k, success_rate=k / max(n, 1), success_lo=lo, success_hi=hi,
                         final_dist_cm=m, final_dist_lo=mlo, final_dist_hi=mhi, steps_mean=steps[0]))
    return rows


def turn_over_rows(result: CrosscheckResult) -> list[dict]:
    """Per engine: pushes that turned the object over, and success where the goal needs a turn."""
    rows = []
    for engine, eps in result.episodes.items():
        executed = [s for e in eps for s in e.steps if s.executed]
        k = sum(s.turn_over_deg >= TURN_OVER_DEG for s in executed)
        lo, hi = wilson_interval(k, len(executed))
        need = [e for e in eps if e.goal_turn_deg >= GOAL_TURN_DEG]
        ks = sum(e.success for e in need)
        slo, shi = wilson_interval(ks, len(need))
        rows.append(dict(engine=engine, executed_pushes=len(executed), turned_over=k, turned_over_share=k / max(len(executed), 1),
                         turned_over_lo=lo, turned_over_hi=hi, episodes_turn_goal=len(need), turn_goal_successes=ks,
                         turn_goal_lo=slo, turn_goal_hi=shi))
    return rows


def resync_turn_over_rows(result: CrosscheckResult) -> list[dict]:
    """Per recording engine: its pushes executed again in the other engine from the same pre-step
    pose (`resync`), paired on whether each turned the object over (>= TURN_OVER_DEG): one push's
    physics with the policy's own pushes and states, no compounding."""
    rows = []
    for src in ENGINES:
        rs = [r for r in result.replays if r.source == src and r.mode == "resync" and r.executed_source and r.executed_replay]
        if not rs:
            continue
        c = paired_counts([r.turn_over_source_deg >= TURN_OVER_DEG for r in rs],
                          [r.turn_over_replay_deg >= TURN_OVER_DEG for r in rs])
        rows.append(dict(source=src, replay_in=[e for e in ENGINES if e != src][0], pushes=len(rs), both=c["both"],
                         source_only=c["a_only"], replay_only=c["b_only"], neither=c["neither"], mcnemar_p=c["mcnemar_p"]))
    return rows


def replay_rows(result: CrosscheckResult) -> list[dict]:
    """Per (source, mode, step): mean / median / max divergence over episodes."""
    rows = []
    keys = sorted({(r.source, r.mode, r.step) for r in result.replays})
    for src, mode, step in keys:
        rs = [r for r in result.replays if (r.source, r.mode, r.step) == (src, mode, step)]
        t = np.array([r.translation_cm for r in rs])
        a = np.array([r.rotation_deg for r in rs])
        rows.append(dict(source=src, replay_in=[e for e in ENGINES if e != src][0], mode=mode, step=step, n=len(rs),
                         trans_cm_mean=t.mean(), trans_cm_median=float(np.median(t)), trans_cm_max=t.max(),
                         rot_deg_mean=a.mean(), rot_deg_median=float(np.median(a)), rot_deg_max=a.max(),
                         executed_mismatch=sum(r.executed_source != r.executed_replay for r in rs),
                         substituted=sum(r.substituted for r in rs)))
    return rows


def _write_csv(path: Path, rows: list[dict]) -> None:
    if not rows:
        path.write_text("")
        return
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def _episode_rows(result: CrosscheckResult) -> list[dict]:
    rows = []
    for engine, eps in result.episodes.items():
        for e in eps:
            rows.append(dict(engine=engine, seed=e.seed, object=e.object_name, success=int(e.success), steps=len(e.steps),
                             final_dist_cm=e.final_goal_distance * 100.0, failure=e.failure,
                             executed=sum(s.executed for s in e.steps), goal_turn_deg=e.goal_turn_deg,
                             max_turn_over_deg=e.max_turn_over_deg))
    return rows


def write_report(result: CrosscheckResult, out_dir: Path, command: str) -> dict[str, Path]:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {k: out_dir / n for k, n in (("md", "crosscheck.md"), ("episodes", "episodes.csv"),
                                          ("replay", "replay.csv"), ("steps", "replay_steps.csv"), ("png", "crosscheck.png"))}
    closed, rep = closed_loop_rows(result), replay_rows(result)
    _write_csv(paths["episodes"], _episode_rows(result))
    if result.replays:
        _write_csv(paths["replay"], rep)
        _write_csv(paths["steps"], [dc.asdict(r) for r in result.replays])
    else:
        del paths["replay"], paths["steps"]
    plot(result, paths["png"])
    c = result.config
    lines = [
        "# Drake vs MuJoCo twin: cross-check",
        "",
        f"Command: `{command}`",
        "",
        f"Variant `{c.variant}`, object set `{c.object_set}`, policy `{c.policy}`"
        + (f" (`{c.checkpoint}`)" if c.checkpoint else "")
        + "".join(f", `{o}`" for o in c.observation)
        + "".join(f", `{k}={v}`" for k, v in c.env_overrides.items())
        + f", {c.episodes} episodes, seeds {c.seed}..{c.seed + c.episodes - 1}. "
        "Same seed = same object, initial pose and goal in both engines.",
        "",
        "## Closed loop (each engine acts on its own observations)",
        "",
        "| engine | success | 95% Wilson | final goal distance (cm), mean | 95% t interval | mean steps |",
        "|---|---|---|---|---|---|",
    ]
    for r in closed:
        lines.append(
            f"| {r['engine']} | {r['successes']}/{r['episodes']} ({100 * r['success_rate']:.0f}%) | "
            f"[{100 * r['success_lo']:.0f}%, {100 * r['success_hi']:.0f}%] | {r['final_dist_cm']:.2f} | "
            f"[{r['final_dist_lo']:.2f}, {r['final_dist_hi']:.2f}] | {r['steps_mean']:.2f} |"
        )
    pair = paired_outcomes(result)
    dd = pair["dist_diff_cm"]
    lines += [
        "",
        f"Paired by seed: both succeed {pair['both']}, Drake only {pair['drake_only']}, twin only {pair['mujoco_only']}, "
        f"neither {pair['neither']}; exact McNemar p = {pair['mcnemar_p']:.3g}. Final distance, twin minus Drake: "
        f"{dd[0]:.2f} cm [{dd[1]:.2f}, {dd[2]:.2f}] (95% t, paired).",
        "",
    ]
    turns = turn_over_rows(result)
    if any(r["episodes_turn_goal"] or r["turned_over"] for r in turns):
        lines += [
            f"## Turning the object over (6D): pushes that turned it >= {TURN_OVER_DEG:.0f} deg; episodes whose goal is "
            f">= {GOAL_TURN_DEG:.0f} deg turned over from the start",
            "",
            "| engine | pushes turning it over / executed | 95% Wilson | turn-over goals solved | 95% Wilson |",
            "|---|---|---|---|---|",
        ]
        for r in turns:
            lines.append(
                f"| {r['engine']} | {r['turned_over']}/{r['executed_pushes']} ({100 * r['turned_over_share']:.1f}%) | "
                f"[{100 * r['turned_over_lo']:.1f}%, {100 * r['turned_over_hi']:.1f}%] | "
                f"{r['turn_goal_successes']}/{r['episodes_turn_goal']} | [{100 * r['turn_goal_lo']:.0f}%, {100 * r['turn_goal_hi']:.0f}%] |")
        lines.append("")
    if not result.replays:
        lines += ["Open-loop replays: not run (`--closed-loop-only`).", "",
                  f"Files: `{paths['episodes'].name}` (per episode), `{paths['png'].name}`.", ""]
        paths["md"].write_text("\n".join(lines))
        return paths
    lines += [
        "## Open loop (one engine's steps replayed in the other): object pose divergence after each step",
        "",
        "`command`: the contact point, normal and motion the recording engine executed, sent straight to the other backend. "
        "`resync`: the same, but before each step the object is put at the recording engine's pre-step pose (one push's error, no history). "
        "`action`: the point index + motion, through the other env (the index picks a point of its own cloud; "
        "`subst.` counts steps where it was no object point there and the nearest object point to the recorded contact was used).",
        "",
        "| recorded in | replayed in | mode | step | n | translation cm: mean / median / max | rotation deg: mean / median / max | executed differs | subst. |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rep:
        lines.append(
            f"| {r['source']} | {r['replay_in']} | {r['mode']} | {r['step']} | {r['n']} | "
            f"{r['trans_cm_mean']:.2f} / {r['trans_cm_median']:.2f} / {r['trans_cm_max']:.2f} | "
            f"{r['rot_deg_mean']:.2f} / {r['rot_deg_median']:.2f} / {r['rot_deg_max']:.2f} | {r['executed_mismatch']} | {r['substituted']} |"
        )
    resync_turns = resync_turn_over_rows(result)
    if any(r["both"] + r["source_only"] + r["replay_only"] for r in resync_turns):
        lines += [
            "",
            f"## The same push from the same pose (`resync`): did it turn the object over (>= {TURN_OVER_DEG:.0f} deg) in each engine?",
            "",
            "Pushes executed in both engines, paired; the policy's own pushes and pre-step poses, one push each (no history).",
            "",
            "| recorded in | replayed in | pushes | both | recording engine only | replaying engine only | neither | exact McNemar p |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in resync_turns:
            lines.append(f"| {r['source']} | {r['replay_in']} | {r['pushes']} | {r['both']} | {r['source_only']} | "
                         f"{r['replay_only']} | {r['neither']} | {r['mcnemar_p']:.3g} |")
    lines += ["", f"Files: `{paths['episodes'].name}` (per episode), `{paths['replay'].name}` (table above), "
              f"`{paths['steps'].name}` (every replayed step), `{paths['png'].name}`.", ""]
    paths["md"].write_text("\n".join(lines))
    return paths


def plot(result: CrosscheckResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    styles = {("drake", "command"): ("C0", "-"), ("drake", "resync"): ("C0", ":"), ("drake", "action"): ("C0", "--"),
              ("mujoco", "command"): ("C1", "-"), ("mujoco", "resync"): ("C1", ":"), ("mujoco", "action"): ("C1", "--")}
    for (src, mode), (color, ls) in styles.items():
        rs = [r for r in result.replays if r.source == src and r.mode == mode]
        if not rs:
            continue
        steps = sorted({r.step for r in rs})
        for ax, key in ((axes[0], "translation_cm"), (axes[1], "rotation_deg")):
            for r in rs:
                ax.plot(r.step, getattr(r, key), "o", color=color, alpha=0.25, ms=3)
            mean = [np.mean([getattr(r, key) for r in rs if r.step == s]) for s in steps]
            other = "mujoco" if src == "drake" else "drake"
            ax.plot(steps, mean, ls, color=color, lw=2, label=f"{src} -> {other}, {mode}")
    axes[0].set(xlabel="step", ylabel="object translation divergence (cm)", title="open-loop replay")
    axes[1].set(xlabel="step", ylabel="object rotation divergence (deg)", title="open-loop replay")
    if result.replays:
        axes[0].legend(fontsize=8)
    from matplotlib.ticker import MaxNLocator

    for ax in axes[:2]:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    rows = closed_loop_rows(result)
    x = np.arange(len(rows))
    rate = np.array([r["success_rate"] for r in rows])
    err = np.array([[r["success_rate"] - r["success_lo"] for r in rows], [r["success_hi"] - r["success_rate"] for r in rows]])
    axes[2].bar(x - 0.2, rate, 0.4, yerr=err, capsize=4, color=["C0", "C1"], label="success (95% Wilson)")
    ax2 = axes[2].twinx()
    d = np.array([r["final_dist_cm"] for r in rows])
    derr = np.array([[r["final_dist_cm"] - r["final_dist_lo"] for r in rows], [r["final_dist_hi"] - r["final_dist_cm"] for r in rows]])
    ax2.bar(x + 0.2, d, 0.4, yerr=np.nan_to_num(derr), capsize=4, color=["C0", "C1"], alpha=0.45, hatch="//")
    axes[2].set_xticks(x, [r["engine"] for r in rows])
    axes[2].set(ylim=(0, 1.05), ylabel="success rate (solid)", title="closed loop")
    ax2.set_ylabel("final goal distance, cm (hatched, 95% t)")
    fig.suptitle(f"{result.config.variant} / {result.config.object_set} / {result.config.policy}: {result.config.episodes} episodes")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
