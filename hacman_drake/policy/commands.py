"""`hacman-drake run`: a policy closes the loop inside one Drake Simulator, episode after episode."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hacman_drake.cli_args import env_opts, out_dir, positive_int


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("run", help="run a policy as a Drake system in whole simulated episodes")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--checkpoint", help="checkpoint folder (default: the shipped single-cube checkpoint)")
    src.add_argument("--policy", choices=["scripted"], help="use the scripted push instead of a checkpoint")
    p.add_argument("--object", default=None,
                   help="object name or object-set name (default: the set the variant trains on)")
    p.add_argument("--variant", default=None,
                   help="task variant, planar or 6D goals (default: the checkpoint's own, from its meta.json; else single-planar)")
    p.add_argument("--episodes", type=positive_int, default=10)
    p.add_argument("--max-steps", type=positive_int, default=10)
    p.add_argument("--seed", type=int, default=0,
                   help="episode i is drawn from its own generator seeded seed + i; eval seeds its envs differently, so the episodes are not the same ones (models/checkpoints/single-planar/RUN_VS_EVAL.md)")
    p.add_argument("--device", default="auto")
    p.add_argument("--goal-source", choices=["ground_truth", "registration"], default="ground_truth",
                   help="goal flow from ground truth, or from registration to a goal cloud recorded at reset")
    p.add_argument("--out", type=out_dir, default="run_out", help="folder for critic-map PNGs and results")
    p.add_argument("--meshcat", action="store_true", help="show the scene and critic maps live in Meshcat")
    p.add_argument("--pictures", choices=["first", "tilt"], default="first",
                   help="critic-map PNGs of episode 0, or of the first episode in which one push tilted "
                        f"the object by >= {TILT_PICTURE_DEG:.0f} degrees (a tip over or a flip; 6D goals)")
    p.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE",
                   help="env config override, e.g. scene_objects=5 for a cluttered bin (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="run the checkpoint's weights at another observation (the keys eval --set takes), e.g. "
                        "obs.num_object_points=400; obs.dense_map=true decides on every observed object point, scored "
                        "with the learner's subsample as context (a learner that subsamples is shown that way by "
                        "default, deciding on its own points as eval does; false shows its own points only); "
                        "obs.map_subsamples=32 acts on, and shows, the mean of 32 subsamples' maps")
    p.set_defaults(func=run_command)


TILT_PICTURE_DEG = 45.0


def _wants_dense_map(cfg, overrides: list[str]) -> bool:
    """Whether `run` shows the maps at every observed object point by itself (display only,
    HybridPolicy.show_dense) for a checkpoint of config `cfg`: HACMan with per-point maps and one
    primitive, a learner that subsamples the env's object points, and no obs.dense_map from the user.
    Deciding on every point (obs.dense_map) would change the policy: the planar cpu-small one
    solved 0.54 that way against 0.93 on its own points (models/checkpoints/single-planar/RESULTS.md)."""
    from hacman_drake.learning.networks import dense_map_supported
    from hacman_drake.perception.point_cloud import PerceptionConfig

    if any(o.split("=")[0].strip() == "obs.dense_map" for o in overrides):
        return False
    return dense_map_supported(cfg) and 0 < cfg.obs.num_object_points < PerceptionConfig().num_object_points


def _policy(args):
    from hacman_drake.learning.checkpoint import load_checkpoint_config
    from hacman_drake.policy.checkpoint_policy import find_default_checkpoint, load_greedy_policy
    from hacman_drake.policy.scripted import ScriptedPolicy

    if args.policy == "scripted":
        if args.set:
            raise SystemExit("hacman-drake run: --set changes a checkpoint's observation; the scripted policy has none")
        return "scripted", ScriptedPolicy()
    path = args.checkpoint or find_default_checkpoint()
    if path is None:
        raise SystemExit("hacman-drake run: no --checkpoint given and no shipped checkpoint under models/checkpoints/")
    if not Path(path).exists():
        raise SystemExit(f"hacman-drake run: checkpoint {path} does not exist")
    _, cfg, _ = load_checkpoint_config(path)  # the config alone decides on dense maps: the weights load once
    dense = _wants_dense_map(cfg, args.set)
    policy = load_greedy_policy(path, device=args.device, observation=args.set)
    if dense:
        policy.show_dense = True  # display only: the decision stays the learner's own, as eval's
        print(f"run: the learner sees {policy.obs_cfg.num_object_points} object points; its maps are shown at every "
              "observed object point, scored with its subsample as context, and it decides on its own points "
              "as eval does (--set obs.dense_map=true decides on every point too, --set obs.dense_map=false "
              "shows the learner's own points)")
    if getattr(policy, "observes_state", False) and args.goal_source != "ground_truth":
        from hacman_drake.config_checks import ConfigError

        raise ConfigError(f"{path} is a state-input baseline: it observes the goal pose, so it needs "
                          f"--goal-source ground_truth (a registered goal cloud has no pose)")
    return f"checkpoint {path}", policy


def run_command(args: argparse.Namespace) -> int:
    """The episodes, with what `eval` reports in one line (bad checkpoint, variant, object set)."""
    import sys

    from hacman_drake.config_checks import ConfigError
    from hacman_drake.envs.pose_alignment import VARIANT_CONFIGS
    from hacman_drake.learning.checkpoint import CheckpointError
    from hacman_drake.task.clutter import ClutterError

    if args.variant is None:
        from hacman_drake.learning.checkpoint import checkpoint_variant

        trained = checkpoint_variant(args.checkpoint) if args.checkpoint else None  # --policy: no checkpoint
        args.variant = trained if trained in VARIANT_CONFIGS else "single-planar"
        if trained is not None and trained != args.variant:
            print(f"hacman-drake run: {args.checkpoint} was trained on {trained!r}, which `run` does not build; "
                  f"running {args.variant} (pass --variant)", file=sys.stderr)
    if args.variant not in VARIANT_CONFIGS:
        print(f"hacman-drake run: unknown variant {args.variant!r}; known: {sorted(VARIANT_CONFIGS)}", file=sys.stderr)
        return 2
    if args.object is None:
        from hacman_drake.envs import variant_object_set

        args.object = variant_object_set(args.variant)
    try:
        return _run_episodes(args)
    except (CheckpointError, ConfigError, ClutterError) as err:
        print(f"hacman-drake run: {err}", file=sys.stderr)
        return 2
    except KeyError as err:  # unknown object or object set
        print(f"hacman-drake run: {err.args[0]}", file=sys.stderr)
        return 2


def _picture_episode(res, i: int, out: Path) -> None:
    """One critic-map PNG per decision of episode i, titled with the tilt that push caused."""
    from hacman_drake.viz.critic_map import plot_critic_map

    for k, cmap in enumerate(res.critic_maps):
        if cmap is not None:
            tilt = f", object tilted {res.tilt_deg[k]:.0f} deg" if k < len(res.tilt_deg) else ""
            plot_critic_map(cmap, out / f"critic_map_ep{i}_step{k}.png", f"episode {i}, decision {k}{tilt}")


def _run_episodes(args: argparse.Namespace) -> int:
    import json

    from hacman_drake.config_checks import ConfigError
    from hacman_drake.task.clutter import with_clutter
    from hacman_drake.task.episodes import sample_episode
    from hacman_drake.envs.pose_alignment import VARIANT_CONFIGS, PoseAlignmentConfig
    from hacman_drake.task.summary import summarize
    from hacman_drake.objects.dataset import load_object_set
    from hacman_drake.policy.run_loop import PolicyRunner
    from hacman_drake.scenario import load_scenario
    from hacman_drake.viz.critic_map import show_critic_map

    name, policy = _policy(args)
    variant = dict(VARIANT_CONFIGS[args.variant])
    mode = getattr(policy, "mode", "point")  # a baseline's action mode (envs/action_modes.py)
    layout = getattr(policy, "layout", None)  # a checkpoint trained with App. C options or two primitives
    trained = {} if layout is None else dict(primitives=layout.primitives, contact=layout.contact,
                                             motion=layout.motion, contact_offset=layout.contact_offset)
    try:
        config = PoseAlignmentConfig(**{**variant, "object_set": args.object, "max_steps": args.max_steps,
                                        "goal_source": args.goal_source, "action_mode": mode, **trained,
                                        **env_opts(args.env_opt)})
    except TypeError as err:  # an --env-opt that is no config key
        raise ConfigError(f"--env-opt: {err}") from err
    scenario = load_scenario(config.scenario_file)
    objects = load_object_set(args.object)
    scene_pool = objects if config.scene_object_set is None else load_object_set(config.scene_object_set)
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        print(f"Meshcat: {meshcat.web_url()}")
    runner = PolicyRunner(policy, config, scenario, meshcat=meshcat)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    opts = "".join(f", {o}" for o in args.env_opt)
    print(f"run: {name}, object set {args.object}, variant {args.variant}{opts}, {args.episodes} episodes")
    results, pictured = [], False
    for i in range(args.episodes):
        rng = np.random.default_rng(args.seed + i)
        episode = sample_episode(objects, config.task, scenario.bin_bounds, config.placement_margin, config.planar_goal_range, rng)
        episode = with_clutter(episode, scene_pool, config.scene_objects, scenario.bin_bounds, config.scene_seed,
                               config.scene_clearance)
        res = runner.run_episode(episode, keep_frames=(i == 0))
        results.append(res)
        truth = (f"; actual: {100 * res.true_goal_distance:.1f} cm, success {res.true_success}"
                 if args.goal_source == "registration" else "")
        print(f"episode {i} (seed {args.seed + i}, {res.object_name}): steps {res.steps}, "
              f"final goal distance {100 * res.goal_distance:.1f} cm, success {res.success}"
              + (f" ({res.failure})" if res.failure else "") + truth)
        if i == 0 and meshcat is not None:
            for cmap in res.critic_maps:
                if cmap is not None:
                    show_critic_map(meshcat, cmap)
        if not pictured and (args.pictures == "first" or res.max_tilt_deg >= TILT_PICTURE_DEG):
            _picture_episode(res, i, out)
            pictured = True
    if not pictured:
        print(f"no episode tilted the object by >= {TILT_PICTURE_DEG:.0f} degrees in one push; no critic-map PNGs")
    stats = summarize([r.record() for r in results])
    k, k_true, n = stats["successes"], stats["actual_successes"], stats["episodes"]
    lo, hi = stats["ci95"]
    summary = {
        "policy": name, "object_set": args.object, "variant": args.variant, "episodes": n,
        "observation_overrides": args.set,
        **({"decision_rule": policy.obs_cfg.decision_rule, "maps_shown_dense": bool(getattr(policy, "show_dense", False))}
           if getattr(policy, "obs_cfg", None) is not None else {}),
        "goal_source": args.goal_source,
        "success_rate": stats["success_rate"], "ci95": stats["ci95"],
        # the paper's Table 7: flow success (what the robot believes) vs actual success (ground truth)
        "actual_success_rate": stats["actual_success_rate"], "actual_ci95": stats["actual_ci95"],
        "mean_final_goal_distance_m": float(np.nanmean([r.goal_distance for r in results])),
        "per_category": stats["per_category"],
        "episodes_detail": [{"seed": args.seed + i, **r.record(), "tilt_deg": [round(t, 1) for t in r.tilt_deg]}
                            for i, r in enumerate(results)],
    }
    (out / "run_results.json").write_text(json.dumps(summary, indent=2))
    if args.goal_source == "registration":
        alo, ahi = summary["actual_ci95"]
        print(f"flow success {k}/{n}, actual success {k_true}/{n} (95% CI {alo:.2f}-{ahi:.2f})")
    print(f"success {k}/{n} = {stats['success_rate']:.2f} (95% CI {lo:.2f}-{hi:.2f}); "
          f"mean final goal distance {100 * summary['mean_final_goal_distance_m']:.1f} cm; wrote {out}/run_results.json")
    if args.meshcat:
        try:
            input("Meshcat is still serving; press Enter to exit.")
        except EOFError:
            pass
    return 0
