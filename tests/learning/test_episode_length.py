"""Longer episodes (paper App. C): `train --max-steps 30` trains them and every result says its length."""

import json

import numpy as np

from hacman_drake import cli
from hacman_drake.envs import episode_steps, make_env


def test_every_variant_states_its_episode_length():
    from hacman_drake.envs import VARIANTS

    assert all(episode_steps(v) == 10 for v in VARIANTS)
    assert episode_steps("single-6d", {"max_steps": 30}) == 30
    env = make_env("toy-6d", seed=0, max_steps=30)
    env.reset(seed=0)
    steps, done = 0, False
    while not done:  # a push that never touches the box: the episode runs its 30 steps
        obs, _, term, trunc, _ = env.step({"point": 0, "motion": np.zeros(3, np.float32)})
        steps, done = steps + 1, term or trunc
    assert steps == 30 and trunc


def test_train_with_30_step_episodes_records_the_length(tmp_path, tiny_cfg):
    from hacman_drake.learning.configs import apply_overrides, save_config

    save_config(apply_overrides(tiny_cfg, ["train.eval_every=1000"]), tmp_path / "tiny.yaml")
    out = tmp_path / "run"
    rc = cli.main(["train", "--variant", "toy-6d", "--max-steps", "30", "--steps", "80", "--workers", "2",
                   "--out", str(out), "--config", str(tmp_path / "tiny.yaml"), "--in-process", "--no-progress",
                   "--device", "cpu"])
    assert rc == 0
    latest = out / "checkpoints" / json.loads((out / "checkpoints" / "latest.json").read_text())["path"]
    meta = json.loads((latest / "meta.json").read_text())
    assert meta["max_steps"] == 30 and meta["env_overrides"]["max_steps"] == 30
    assert meta["episodes"] < 80 // 10  # episodes ran past 10 steps (8 end in 80 steps at the default length)
    # resuming with another length is refused; the eval defaults to the recorded length and says so
    assert cli.main(["train", "--out", str(out), "--resume", "--max-steps", "10", "--in-process"]) == 2
    rc = cli.main(["eval", "--checkpoint", str(out), "--episodes", "2", "--workers", "2", "--in-process",
                   "--out", str(tmp_path / "ev"), "--device", "cpu"])
    assert rc == 0
    assert json.loads((tmp_path / "ev" / "results.json").read_text())["max_steps"] == 30
