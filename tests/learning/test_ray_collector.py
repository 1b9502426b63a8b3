"""Ray actors as env workers behind the Collector interface, on a local Ray."""

import os

import numpy as np
import pytest

from hacman_drake.learning.collect import InProcessCollector


@pytest.mark.slow
def test_ray_collector_steps_like_the_in_process_one_and_survives_a_dead_worker():
    import ray

    from hacman_drake.learning.ray_collector import RayCollector

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        ray_col = RayCollector("toy-planar", 2, seed=3, cpus_per_env=0.5)
        ref_col = InProcessCollector("toy-planar", 2, seed=3)
        obs_r, obs_i = ray_col.reset(), ref_col.reset()
        for a, b in zip(obs_r, obs_i):
            np.testing.assert_array_equal(a["points"], b["points"])
        rng = np.random.default_rng(0)
        for _ in range(5):
            acts = [{"point": int(np.flatnonzero(o["object_mask"] > 0.5)[0]), "motion": rng.uniform(-1, 1, 3).astype(np.float32)}
                    for o in obs_i]
            res_r, res_i = ray_col.step(acts), ref_col.step(acts)
            for r, i in zip(res_r, res_i):
                assert r.reward == i.reward and r.terminated == i.terminated
            obs_i = [i.reset_obs if i.reset_obs is not None else i.obs for i in res_i]
        # kill one worker's process: the next step reports an error with a fresh episode, the run goes on
        pid = ray.get(ray_col.actors[0].__ray_call__.remote(lambda self: os.getpid()))
        os.kill(pid, 9)
        out = ray_col.step([{"point": 0, "motion": np.zeros(3, np.float32)}, None])
        assert out[0].error is not None and "died" in out[0].error and out[0].reset_obs is not None
        ray_col.close()
        ref_col.close()
    finally:
        ray.shutdown()


@pytest.mark.slow
def test_train_collects_through_ray_actors(tmp_path):
    import json

    import ray

    from hacman_drake.cli import main

    try:
        rc = main(["train", "--variant", "toy-planar", "--steps", "60", "--workers", "2", "--out", str(tmp_path / "run"),
                   "--ray", "local", "--config", "cpu-small", "--set", "algo.initial_steps=20",
                   "--set", "train.checkpoint_every=30", "--set", "train.eval_every=1000", "--no-progress"])
    finally:
        ray.shutdown()
    assert rc == 0
    latest = json.loads((tmp_path / "run" / "checkpoints" / "latest.json").read_text())
    assert latest["step"] >= 60
