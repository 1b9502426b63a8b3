"""The full hybrid learner learns the toy push task (seeded; short version of the shipped toy run)."""

import time

import numpy as np
import pytest

from hacman_drake.learning.collect import InProcessCollector
from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.evaluate import run_episodes, summarize
from hacman_drake.learning.train import RunOptions, Trainer

# an easier toy (translation goals only) and a smaller point set so the check fits in a minute
ENV = {"goal_yaw": 0.0, "goal_translation": (0.04, 0.09)}


def _greedy_success(trainer, episodes=30):
    col = InProcessCollector("toy-planar", 5, seed=999, overrides=ENV)
    recs = run_episodes(trainer.policy, col, trainer.cfg.obs, episodes, np.random.default_rng(0))
    return summarize(recs)["success_rate"]


def _run(tmp_path, steps, extra=()):
    cfg = apply_overrides(named_config("cpu-small"), [
        "obs.num_object_points=16", "obs.num_background_points=16", "network.backbone.max_neighbors=8",
        "algo.initial_steps=200", "train.log_every=100", "train.eval_every=100000",
        "train.checkpoint_every=100000", "train.save_buffer=false", *extra])
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "run", seed=0, total_steps=steps, num_workers=4,
                      env_overrides=ENV, processes=False, progress=False, tensorboard=False)
    tr = Trainer(cfg, opts)
    before = _greedy_success(tr)
    t = time.time()
    tr.run()
    return before, _greedy_success(tr), time.time() - t


def test_hybrid_td3_learns_toy_push(tmp_path):
    """1000 steps: after 700 the greedy policy is still on the edge (0.23-0.47 over 30 episodes,
    depending only on the eval's point draws); after 1000 it scored 0.80-1.00 on every draw tried."""
    before, after, wall = _run(tmp_path, steps=1000)
    print(f"greedy success {before:.2f} -> {after:.2f} in {wall:.0f} s")
    assert after >= 0.4 and after - before >= 0.25


@pytest.mark.slow
def test_bf16_learns_like_fp32(tmp_path):
    """Same seed, same short toy run, networks in fp32 and under bf16 autocast: both learn, and
    the greedy success and the training curve agree within the noise of 30 episodes. 1000 steps,
    as test_hybrid_td3_learns_toy_push: at 700 the greedy score hangs on the eval's point draws."""
    import csv

    out = {}
    for prec in ("fp32", "bf16"):
        before, after, wall = _run(tmp_path / prec, steps=1000, extra=[f"network.precision={prec}"])
        rows = list(csv.DictReader(open(tmp_path / prec / "run" / "progress.csv")))
        out[prec] = (before, after, [float(r["train_success"]) for r in rows], wall)
        print(f"{prec}: greedy success {before:.2f} -> {after:.2f} in {wall:.0f} s; "
              f"train success per 100 steps {out[prec][2]}")
    for prec in out:  # both learn: untrained greedy success is 0.03 (fp32) / 0.17 (bf16) here
        assert out[prec][1] >= 0.3
    # two binomial(30) estimates: sd of the difference <= 0.13 at p=0.5; allow 2.5 sd
    assert abs(out["fp32"][1] - out["bf16"][1]) <= 0.33
    curve_gap = np.abs(np.array(out["fp32"][2]) - np.array(out["bf16"][2]))
    assert curve_gap[-3:].mean() <= 0.3


@pytest.mark.slow
def test_hybrid_td3_learns_full_toy_planar(tmp_path):
    """The full toy-planar task (translation + yaw goals) to >= 90% greedy success."""
    cfg = apply_overrides(named_config("cpu-small"), ["algo.initial_steps=300", "train.eval_every=250",
                                                      "train.eval_episodes=20", "train.save_buffer=false"])
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "run", seed=0, total_steps=2500, num_workers=4,
                      processes=False, progress=False, tensorboard=False)
    tr = Trainer(cfg, opts)
    tr.run()
    col = InProcessCollector("toy-planar", 5, seed=999)
    assert summarize(run_episodes(tr.policy, col, cfg.obs, 50, np.random.default_rng(0)))["success_rate"] >= 0.9


@pytest.mark.slow
def test_goal_transform_ablation_learns_the_planar_toy(tmp_path):
    """"No Flow (Goal Pose)" trains through the same learner and learns planar goals as flow does
    (measured here: 0.00 -> 0.53 in 700 steps; flow 0.03 -> 0.50). "No Flow (Goal PC)" learns far
    more slowly (0.07 -> 0.17 after 2000 steps, flow 1.00; learning/README.md), so it has no such check."""
    before, after, wall = _run(tmp_path, steps=700, extra=["obs.goal_encoding=goal_transform"])
    print(f"goal_transform: greedy success {before:.2f} -> {after:.2f} in {wall:.0f} s")
    assert after >= 0.3 and after > before
