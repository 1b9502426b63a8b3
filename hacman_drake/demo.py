"""`hacman-drake demo`: a few episodes of the bin task with a policy, a Meshcat recording and a picture.

The default policy is the shipped single-cube planar checkpoint when one exists under
models/checkpoints/, else the scripted push; `--policy scripted` forces the script.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hacman_drake.cli_args import env_opts, out_dir, positive_int


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("demo", help="run a few episodes with a policy and write a recording")
    p.add_argument("--episodes", type=positive_int, default=3)
    p.add_argument("--variant", default="single-planar")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=out_dir, default="demo_out", help="output folder (HTML recording, PNGs)")
    p.add_argument("--policy", default="auto", help="auto | scripted | PATH to a checkpoint")
    p.add_argument("--meshcat", action="store_true", help="serve the live Meshcat view instead of only recording")
    p.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE",
                   help="make_env override, e.g. scene_objects=5 for a cluttered bin (repeatable)")
    p.set_defaults(func=run_demo)


def _load_policy(choice: str):
    from hacman_drake.policy.scripted import ScriptedPolicy

    if choice == "scripted":
        return "scripted", ScriptedPolicy()
    try:
        from hacman_drake.policy.checkpoint_policy import find_default_checkpoint, load_greedy_policy
    except ImportError:
        return "scripted", ScriptedPolicy()
    path = find_default_checkpoint() if choice == "auto" else Path(choice)
    if path is None:
        return "scripted", ScriptedPolicy()
    return f"checkpoint {path}", load_greedy_policy(path)


def run_demo(args: argparse.Namespace) -> int:
    """The episodes, with what `eval` reports in one line (bad checkpoint, variant)."""
    import sys

    from hacman_drake.config_checks import ConfigError
    from hacman_drake.envs.pose_alignment import VARIANT_CONFIGS

    if args.variant not in VARIANT_CONFIGS:  # the Drake variants: the demo records the Drake scene
        print(f"hacman-drake demo: unknown variant {args.variant!r}; known: {sorted(VARIANT_CONFIGS)}",
              file=sys.stderr)
        return 2
    import dataclasses as dc

    from hacman_drake.envs.pose_alignment import PoseAlignmentConfig
    from hacman_drake.task.clutter import ClutterError

    known = {f.name for f in dc.fields(PoseAlignmentConfig)}
    unknown = sorted(set(env_opts(args.env_opt)) - known - {"engine"})
    if unknown or "engine" in env_opts(args.env_opt):
        print(f"hacman-drake demo: --env-opt {', '.join(unknown) or 'engine'} is not an option of the Drake env; "
              f"known: {sorted(known - {'engine'})}", file=sys.stderr)
        return 2
    try:
        from hacman_drake.learning.checkpoint import CheckpointError
    except ImportError:  # a build without the learner: only the scripted policy
        CheckpointError = ConfigError  # noqa: N806
    try:
        return _demo(args)
    except (CheckpointError, ConfigError, ClutterError) as err:
        print(f"hacman-drake demo: {err}", file=sys.stderr)
        return 2


def _demo(args: argparse.Namespace) -> int:
    from pydrake.geometry import Meshcat

    from hacman_drake.envs import make_env
    from hacman_drake.viz.cloud_plot import plot_observation
    from hacman_drake.viz.meshcat_scene import frame_bin, set_goal_ghost

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meshcat = Meshcat()
    if args.meshcat:
        print(f"Meshcat live view: {meshcat.web_url()}")
    name, policy = _load_policy(args.policy)  # first: a bad checkpoint fails before the scene is built
    overrides = env_opts(args.env_opt)
    env = make_env(args.variant, seed=args.seed, meshcat=meshcat, **overrides)
    opts = "".join(f", {k}={v}" for k, v in overrides.items())
    print(f"demo: variant {args.variant}{opts}, policy {name}, {args.episodes} episodes, output in {out.resolve()}")
    successes = 0
    written = []
    for ep in range(args.episodes):
        obs, info = env.reset(seed=args.seed + ep)
        station = env.unwrapped.task_diagram.station
        frame_bin(meshcat, station.scenario.bin_bounds)
        set_goal_ghost(meshcat, station, env.unwrapped.goal_pose)
        # One recording per episode: every reset restarts simulated time at 0, so episodes
        # recorded into one animation would overwrite each other's frames.
        vis = station.meshcat_visualizer
        vis.DeleteRecording()
        vis.StartRecording(False)
        plot_observation(obs, out / f"episode{ep}_initial_cloud.png", f"episode {ep}: initial observation, goal flow (blue), goal (green)")
        t0 = time.perf_counter()
        steps, done = 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy.decide(obs).action)
            steps += 1
            done = terminated or truncated
            clutter = f", scene objects in bin {info['scene_objects_in_bin']}/{info['scene_objects']}" if "scene_objects" in info else ""
            print(f"  ep {ep} step {steps}: goal distance {info['goal_distance'] * 100:.1f} cm, executed {info['action_executed']}{clutter}")
        successes += int(info["success"])
        print(
            f"episode {ep}: steps {steps}, final goal distance {info['goal_distance'] * 100:.1f} cm, "
            f"success {info['success']}{' (' + info['failure'] + ')' if info['failure'] else ''}, "
            f"{time.perf_counter() - t0:.1f} s wall"
        )
        vis.StopRecording()
        vis.PublishRecording()
        page = meshcat.StaticHtml()
        (out / f"recording_episode{ep}.html").write_text(page)
        if ep == 0:
            (out / "recording.html").write_text(page)
        written.append(f"recording_episode{ep}.html")
    plot_observation(obs, out / "final_cloud.png", "final observation and remaining goal flow")
    html = out / "recording.html"
    print(f"success {successes}/{args.episodes}; wrote {html} (episode 0; {', '.join(written)} per episode; "
          f"the goal pose is the translucent green ghost) and point-cloud PNGs to {out}")
    if args.meshcat:
        try:
            input(f"Meshcat is serving the recording at {meshcat.web_url()}; press Enter to exit.")
        except EOFError:  # no terminal attached
            pass
    return 0
