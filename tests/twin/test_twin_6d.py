"""The twin on 6D episodes: starts and goals on any face, turning the cube over, the 6D cross-check."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hacman_drake.control.primitive import PrimitiveCommand
from hacman_drake.envs import make_env
from hacman_drake.poses import pose_error, turn_over_deg
from hacman_drake.twin.crosscheck import CrosscheckConfig, resync_turn_over_rows, run_crosscheck, write_report

REPO = Path(__file__).resolve().parents[2]
CHECKPOINT_6D = REPO / "models/checkpoints/single-6d-fixed-init/checkpoints/ckpt-000015928"


@pytest.fixture(scope="module")
def envs():
    out = {e: make_env("single-6d", seed=0, engine=e) for e in ("drake", "mujoco")}
    yield out
    for env in out.values():
        env.close()


def test_6d_starts_rest_on_the_same_face_in_both_engines(envs):
    off_base = 0
    for seed in range(6):
        poses = {}
        for engine, env in envs.items():
            env.reset(seed=seed)
            e = env.unwrapped
            poses[engine] = (e.object_pose(), e.goal_pose)
        (Xd, Gd), (Xm, Gm) = poses["drake"], poses["mujoco"]
        np.testing.assert_allclose(Gd, Gm)  # the same goal from the same seed
        dt, dr = pose_error(Xd, Xm)
        assert dt < 1.5e-3 and dr < 1.0, (seed, dt, dr)
        off_base += turn_over_deg(np.eye(3), Xd[:3, :3]) > 45.0  # resting on a face other than its base
    assert off_base >= 2


# Two pushes that the quasi-static reference and both engines agree tip the cube onto a side face:
# into the rear face at 5 cm with an upward motion, and a drag across the top face near its far edge.
TIPPING_PUSHES = [((-0.03, 0.0, 0.05), (-1.0, 0.0, 0.0), (1.0, 0.0, 0.6)),
                  ((0.02, 0.0, 0.06), (0.0, 0.0, 1.0), (1.0, 0.0, -0.3))]


@pytest.mark.parametrize("contact, normal, motion", TIPPING_PUSHES)
def test_a_tipping_push_turns_the_cube_onto_the_same_new_face_in_both_engines(envs, contact, normal, motion):
    up = {}
    for engine, env in envs.items():
        env.reset(seed=0)
        backend = env.unwrapped.backend
        X0 = np.eye(4)
        X0[2, 3] = 0.03
        backend.set_object_pose(X0)
        out = backend.execute(PrimitiveCommand(1, np.array(contact), np.array(normal), np.array(motion)))
        X = backend.object_pose()
        assert out.executed
        assert turn_over_deg(np.eye(3), X[:3, :3]) == pytest.approx(90.0, abs=3.0), engine
        assert X[2, 3] == pytest.approx(0.03, abs=1e-3), engine  # at rest on a face
        up[engine] = X[2, :3]  # which face is up, in the cube's frame
    assert up["drake"] @ up["mujoco"] > np.cos(np.radians(3.0))


def test_closed_loop_6d_crosscheck_reports_turn_overs_and_the_paired_test(tmp_path):
    config = CrosscheckConfig(variant="single-6d", policy="random", episodes=2, seed=3, replays=False)
    result = run_crosscheck(config, log=lambda s: None)
    d, m = result.episodes["drake"], result.episodes["mujoco"]
    for a, b in zip(d, m):
        np.testing.assert_allclose(a.X_WG, b.X_WG)
        assert pose_error(a.X_WO0, b.X_WO0)[0] < 1.5e-3
        assert a.steps and b.steps
    assert not result.replays
    paths = write_report(result, tmp_path, "test")
    text = paths["md"].read_text()
    assert "McNemar" in text and "not run" in text and "replay" not in paths
    assert "max_turn_over_deg" in paths["episodes"].read_text()


def test_crosscheck_takes_the_variant_from_the_checkpoint():
    assert CrosscheckConfig(policy="checkpoint", checkpoint=str(CHECKPOINT_6D)).variant == "single-6d-fixed-init"
    assert CrosscheckConfig(policy="checkpoint", checkpoint=str(CHECKPOINT_6D), variant="single-6d").variant == "single-6d"
    assert CrosscheckConfig().variant == "single-planar"


def test_checkpoint_policy_decisions_depend_on_the_episode_seed_only(envs):
    from hacman_drake.policy.checkpoint_policy import load_greedy_policy

    policy = load_greedy_policy(str(CHECKPOINT_6D), device="cpu")
    obs, _ = envs["drake"].reset(seed=4)
    policy.reset(4)
    first = policy.decide(obs).action
    # Other decisions in between (the other engine's, in the cross-check) draw other subsamples:
    others = [policy.decide(obs).action["point"] for _ in range(3)]
    assert any(k != first["point"] for k in others)
    policy.reset(4)
    again = policy.decide(obs).action
    assert first["point"] == again["point"]
    np.testing.assert_array_equal(first["motion"], again["motion"])


def test_resync_replays_pair_each_push_turn_over_in_both_engines(tmp_path):
    """`resync` executes each recorded push again in the other engine from the same pre-step pose
    and records how far it turned the object over in each: the paired per-push tipping measure."""
    config = CrosscheckConfig(variant="single-6d", policy="random", episodes=1, seed=3, replay_modes=("resync",))
    result = run_crosscheck(config, log=lambda s: None)
    assert {r.mode for r in result.replays} == {"resync"}
    for src in ("drake", "mujoco"):
        steps = result.episodes[src][0].steps
        rs = [r for r in result.replays if r.source == src]
        assert [r.turn_over_source_deg for r in rs] == [s.turn_over_deg for s in steps]
        assert all(0.0 <= r.turn_over_replay_deg <= 180.0 for r in rs)
    rows = resync_turn_over_rows(result)
    assert [r["source"] for r in rows] == ["drake", "mujoco"]
    for r in rows:
        paired = [x for x in result.replays if x.source == r["source"] and x.executed_source and x.executed_replay]
        assert r["pushes"] == len(paired) == r["both"] + r["source_only"] + r["replay_only"] + r["neither"]
        assert r["both"] + r["source_only"] == sum(x.turn_over_source_deg >= 60.0 for x in paired)
    text = write_report(result, tmp_path, "test")["md"].read_text()
    turned = any(r["both"] + r["source_only"] + r["replay_only"] for r in rows)
    assert ("The same push from the same pose" in text) == turned
    with pytest.raises(ValueError, match="unknown"):
        CrosscheckConfig(replay_modes=("resync", "flip"))


def test_crosscheck_runs_the_checkpoint_at_the_observation_it_is_given():
    """`crosscheck --set obs.map_subsamples=4` acts on averaged maps in both engines (one policy)."""
    from hacman_drake.twin import crosscheck

    config = CrosscheckConfig(policy="checkpoint", checkpoint=str(CHECKPOINT_6D), observation=("obs.map_subsamples=4", "obs.map_points=env"))
    policy = crosscheck.make_policy(config)
    assert policy.obs_cfg.map_subsamples == 4 and policy.obs_cfg.scores_env_points
    assert crosscheck.make_policy(CrosscheckConfig(policy="checkpoint", checkpoint=str(CHECKPOINT_6D))).obs_cfg.map_subsamples == 1


def test_crosscheck_refuses_an_observation_without_a_checkpoint(tmp_path, capsys):
    from hacman_drake.cli import main

    assert main(["crosscheck", "--policy", "random", "--set", "obs.map_subsamples=4", "--out", str(tmp_path / "o")]) == 2
    assert "--set applies to a --checkpoint" in capsys.readouterr().err
