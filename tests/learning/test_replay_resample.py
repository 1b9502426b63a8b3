"""algo.replay_resample: the buffer keeps whole observations, each update draws fresh subsamples."""

import numpy as np
import pytest
import torch

from hacman_drake.learning.agents import make_agent
from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.observations import resample_batch, stack, tile_obs, to_learner_obs
from hacman_drake.learning.train import RunOptions, Trainer, batch_to_tensors, resample_sample

from tests.learning.test_dense_map import _env_obs

RUN = ["algo.replay_resample=true", "algo.initial_steps=0", "algo.batch_size=8", "train.buffer_size=200", "train.eval_every=1000",
       "obs.num_object_points=8", "obs.num_background_points=8"]


def _whole(obs: dict) -> dict:
    from hacman_drake.learning.observations import full_obs_config

    return to_learner_obs(obs, full_obs_config(named_config("cpu-small").obs), np.random.default_rng(0))


def test_a_resample_draws_valid_points_of_each_kind_and_keeps_the_chosen_one():
    cfg = named_config("cpu-small").obs
    full = stack([_whole(_env_obs(np.random.default_rng(s))) for s in range(4)])
    obj = (full["valid"] > 0.5) & (full["object_mask"] > 0.5)
    keep = np.array([np.flatnonzero(o)[-1] for o in obj])  # each observation's last object point
    sub, pos = resample_batch(full, cfg, np.random.default_rng(0), keep_b=keep)
    assert sub["points"].shape == (4, 64, 3) and sub["valid"].shape == (4, 64)
    for b in range(4):
        np.testing.assert_allclose(sub["points"][b, pos[b]], full["points"][b, keep[b]], atol=1e-3)
        assert sub["object_mask"][b, pos[b]] == 1.0
        assert sub["object_mask"][b, :32].sum() == 32 and sub["object_mask"][b, 32:].sum() == 0
        assert sub["valid"][b].sum() == 64
        # each drawn point is one of the observation's, of its own kind
        for i in range(64):
            row = int(np.argmin(np.abs(full["points"][b] - sub["points"][b, i]).sum(1)))
            assert bool(obj[b, row]) == (i < 32) and full["valid"][b, row] == 1.0


def test_draws_are_uniform_and_short_groups_are_padded():
    cfg = apply_overrides(named_config("cpu-small"), ["obs.num_object_points=4", "obs.num_background_points=4"]).obs
    n = 10
    valid = np.ones((1, n), np.float32)
    valid[0, 9] = 0.0
    mask = np.zeros((1, n), np.float32)
    mask[0, :6] = 1.0  # 6 object points, 3 valid background points (6, 7, 8)
    pts = np.arange(n * 3, dtype=np.float32).reshape(1, n, 3) / 30.0
    full = {"points": pts, "flow": np.zeros_like(pts), "object_mask": mask, "valid": valid}
    counts = np.zeros(n)
    rng = np.random.default_rng(0)
    for _ in range(3000):
        sub, _ = resample_batch(full, cfg, rng)
        assert sub["valid"][0].sum() == 7 and sub["valid"][0, 7] == 0.0  # 4 + 3, one padded slot
        rows = np.rint(sub["points"][0, :, 0] * 30.0 / 3.0).astype(int)[sub["valid"][0] > 0.5]
        counts[rows] += 1
    assert np.all(np.abs(counts[:6] / 3000 - 4 / 6) < 0.04)  # each object point in 4 of 6 draws
    np.testing.assert_array_equal(counts[6:9], 3000)
    assert counts[9] == 0
    with pytest.raises(ValueError, match="not a valid object point"):
        resample_batch(full, cfg, rng, keep_b=np.array([7]))


def test_the_target_over_k_copies_of_one_subsample_is_the_target_over_one():
    cfg = apply_overrides(named_config("cpu-small"), ["algo.replay_resample=true", "algo.target_subsamples=3",
                                                      "algo.target_noise=0"])
    agent = make_agent(cfg, "cpu", seed=0)
    full = stack([_whole(_env_obs(np.random.default_rng(s))) for s in range(3)])
    obj = (full["valid"] > 0.5) & (full["object_mask"] > 0.5)
    s = {"obs": full, "next_obs": full, "point": np.array([np.flatnonzero(o)[0] for o in obj]),
         "motion": np.zeros((3, 3), np.float32), "reward": np.full(3, -1.0, np.float32),
         "terminated": np.zeros(3, bool)}
    sample = resample_sample(s, cfg, np.random.default_rng(0))
    assert sample["next_obs"]["valid"].shape == (9, 64)
    one = {**sample, "next_obs": {k: v[:3] for k, v in sample["next_obs"].items()}}
    same = {**one, "next_obs": tile_obs(one["next_obs"], 3)}
    with torch.no_grad():
        y1 = agent._target(batch_to_tensors(one, cfg, torch.device("cpu")))
        y3 = agent._target(batch_to_tensors(same, cfg, torch.device("cpu")))
        ymix = agent._target(batch_to_tensors(sample, cfg, torch.device("cpu")))
    torch.testing.assert_close(y1, y3)
    ys = []
    for j in range(3):  # the mean of the three subsamples' targets
        part = {**sample, "next_obs": {k: v[3 * j:3 * j + 3] for k, v in sample["next_obs"].items()}}
        with torch.no_grad():
            ys.append(agent._target(batch_to_tensors(part, cfg, torch.device("cpu"))))
    torch.testing.assert_close(ymix, torch.stack(ys).mean(0), rtol=1e-5, atol=1e-5)


def test_a_run_stores_whole_observations_and_updates_on_fresh_subsamples(tmp_path):
    cfg = apply_overrides(named_config("cpu-small"), RUN + ["algo.target_subsamples=2"])
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "run", total_steps=16, num_workers=2,
                      processes=False, progress=False, tensorboard=False)
    trainer = Trainer(cfg, opts)
    trainer.run()
    buf = trainer.buffer
    assert trainer.env_steps == 16 and len(buf) == 16 and trainer.agent.critic_updates > 0
    assert buf.fps_sizes == (0, 0) and buf.n > 16  # the env's whole observation, no stored plan
    batch = buf.sample(8, np.random.default_rng(0))
    obj = (batch["obs"]["valid"] > 0.5) & (batch["obs"]["object_mask"] > 0.5)
    assert obj[np.arange(8), batch["point"]].all()  # stored points index the whole observation
    # resume: same buffer back, and a config without the option refuses it
    Trainer(cfg, RunOptions(**{**opts.__dict__, "total_steps": 20}), resume=True).run()
    plain = apply_overrides(named_config("cpu-small"), [r for r in RUN if "replay_resample" not in r])
    with pytest.raises(Exception, match="FPS plans|fresh|buffer"):
        Trainer(plain, RunOptions(**{**opts.__dict__, "out_dir": tmp_path / "b", "init_from": tmp_path / "run",
                                     "init_buffer": True}))


def test_replay_resample_refuses_a_buffer_of_subsamples_and_what_it_cannot_redraw(tmp_path):
    plain = apply_overrides(named_config("cpu-small"), [r for r in RUN if "replay_resample" not in r])
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "a", total_steps=8, num_workers=2,
                      processes=False, progress=False, tensorboard=False)
    Trainer(plain, opts).run()
    cfg = apply_overrides(named_config("cpu-small"), RUN)
    with pytest.raises(Exception, match="whole env observations"):
        Trainer(cfg, RunOptions(**{**opts.__dict__, "out_dir": tmp_path / "b", "init_from": tmp_path / "a",
                                   "init_buffer": True}))
    with pytest.raises(ValueError, match="target_subsamples"):
        apply_overrides(named_config("cpu-small"), ["algo.target_subsamples=2"])
    with pytest.raises(ValueError, match="replay_resample"):
        apply_overrides(named_config("cpu-small"), ["algo.replay_resample=true", "obs.input=state",
                                                    "algo.contact_mode=regress"])
