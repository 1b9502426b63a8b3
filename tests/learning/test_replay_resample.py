"""algo.replay_resample: the buffer keeps whole observations, each update draws fresh subsamples."""

import numpy as np
import pytest
import torch

from hacman_drake.learning.agents import make_agent
from hacman_drake.learning.configs import apply_overrides, named_config
from hacman_drake.learning.observations import draw_subsample, to_learner_obs
from hacman_drake.learning.replay_buffer import ReplayBuffer
from hacman_drake.learning.train import RunOptions, Trainer, batch_to_tensors

from tests.learning.test_dense_map import _env_obs

RUN = ["algo.replay_resample=true", "algo.initial_steps=0", "algo.batch_size=8", "train.buffer_size=200", "train.eval_every=1000",
       "obs.num_object_points=8", "obs.num_background_points=8"]


def tile_obs(obs: dict, k: int) -> dict:
    """k copies of a batch, copy-major, as sample_subsampled lays out s' (row j * B + b)."""
    return {key: np.concatenate([v] * k) for key, v in obs.items()}


def _whole(obs: dict) -> dict:
    from hacman_drake.learning.observations import full_obs_config

    return to_learner_obs(obs, full_obs_config(named_config("cpu-small").obs), np.random.default_rng(0))


def _whole_buffer(n_obs: int = 4) -> tuple[ReplayBuffer, list[dict]]:
    """Whole observations in a buffer, transitions i -> i + 1, each choosing its last object point."""
    obs = [_whole(_env_obs(np.random.default_rng(s))) for s in range(n_obs + 1)]
    buf = ReplayBuffer(16, len(obs[0]["valid"]), fps_sizes=(0, 0), flow="dense")  # _env_obs flow is not rigid
    handles = [buf.add_obs(o) for o in obs]
    for i in range(n_obs):
        last = int(np.flatnonzero((obs[i]["valid"] > 0.5) & (obs[i]["object_mask"] > 0.5))[-1])
        buf.add(handles[i], last, np.zeros(3, np.float32), -1.0, False, handles[i + 1])
    return buf, obs


def test_a_resample_draws_valid_points_of_each_kind_and_keeps_the_chosen_one():
    cfg = named_config("cpu-small").obs
    buf, whole = _whole_buffer()
    s = buf.sample_subsampled(8, np.random.default_rng(0), cfg, next_copies=2)
    assert s["obs"]["points"].shape == (8, 64, 3) and s["next_obs"]["valid"].shape == (16, 64)
    for b in range(8):
        sub = s["obs"]
        assert sub["object_mask"][b, s["point"][b]] == 1.0
        assert sub["object_mask"][b, :32].sum() == 32 and sub["object_mask"][b, 32:].sum() == 0
        assert sub["valid"][b].sum() == 64
        # each drawn point is one of a stored observation's, of its own kind, rounded as acting rounds it
        f16 = [o["points"].astype(np.float16).astype(np.float32) for o in whole]
        src = next(i for i, p in enumerate(f16) if (p == sub["points"][b, 0]).all(1).any())
        obj = (whole[src]["valid"] > 0.5) & (whole[src]["object_mask"] > 0.5)
        rows = [int(np.flatnonzero((f16[src] == p).all(1))[0]) for p in sub["points"][b]]
        np.testing.assert_allclose(sub["flow"][b], whole[src]["flow"][rows], atol=1e-3)
        assert [bool(obj[r]) for r in rows] == [True] * 32 + [False] * 32
        assert all(whole[src]["valid"][r] == 1.0 for r in rows)
        assert rows[s["point"][b]] == np.flatnonzero(obj)[-1]  # the chosen point, kept


def test_draws_are_uniform_and_short_groups_are_padded():
    cfg = apply_overrides(named_config("cpu-small"), ["obs.num_object_points=4", "obs.num_background_points=4"]).obs
    n = 10
    valid = np.ones((1, n), bool)
    valid[0, 9] = False
    obj = np.zeros((1, n), bool)
    obj[0, :6] = True  # 6 object points, 3 valid background points (6, 7, 8)
    counts = np.zeros(n)
    rng = np.random.default_rng(0)
    for _ in range(3000):
        idx, real, pos = draw_subsample(valid, obj, cfg, rng, keep_b=np.array([2]))
        assert real[0].sum() == 7 and not real[0, 7]  # 4 + 3, one padded slot
        assert idx[0, pos[0]] == 2
        counts[idx[0][real[0]]] += 1
    assert counts[2] == 3000
    others = np.delete(counts[:6], 2) / 3000
    assert np.all(np.abs(others - 3 / 5) < 0.04)  # 3 of the other 5 object points each draw
    np.testing.assert_array_equal(counts[6:9], 3000)
    assert counts[9] == 0
    with pytest.raises(ValueError, match="not a valid object point"):
        draw_subsample(valid, obj, cfg, rng, keep_b=np.array([7]))


def test_the_target_over_k_subsamples_is_the_mean_of_their_targets():
    cfg = apply_overrides(named_config("cpu-small"), ["algo.replay_resample=true", "algo.target_subsamples=3",
                                                      "algo.target_noise=0"])
    agent = make_agent(cfg, "cpu", seed=0)
    buf, _ = _whole_buffer(3)
    sample = buf.sample_subsampled(3, np.random.default_rng(0), cfg.obs, next_copies=3)
    part = lambda j: {**sample, "next_obs": {k: v[3 * j:3 * j + 3] for k, v in sample["next_obs"].items()}}  # noqa: E731
    dev = torch.device("cpu")
    with torch.no_grad():
        ymix = agent._target(batch_to_tensors(sample, cfg, dev))
        ys = [agent._target(batch_to_tensors(part(j), cfg, dev)) for j in range(3)]
        one = part(0)
        y3 = agent._target(batch_to_tensors({**one, "next_obs": tile_obs(one["next_obs"], 3)}, cfg, dev))
    torch.testing.assert_close(ymix, torch.stack(ys).mean(0), rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(y3, ys[0])
    assert not torch.allclose(ys[0], ys[1])  # the subsamples do disagree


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


def test_a_buffer_of_whole_observations_follows_a_fine_tune_to_a_denser_subsample(tmp_path):
    """`--init-from A --init-buffer --set obs.num_object_points=...` with replay_resample in both runs:
    A's whole observations are replayed at B's point counts, and B learns on them from its first step."""
    cfg_a = apply_overrides(named_config("cpu-small"), RUN)
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "a", total_steps=12, num_workers=2,
                      processes=False, progress=False, tensorboard=False)
    a = Trainer(cfg_a, opts)
    a.run()
    denser = apply_overrides(cfg_a, ["obs.num_object_points=16", "obs.num_background_points=16"])
    b = Trainer(denser, RunOptions(**{**opts.__dict__, "out_dir": tmp_path / "b", "total_steps": 4,
                                      "init_from": tmp_path / "a", "init_buffer": True}))
    assert len(b.buffer) == len(a.buffer) == 12
    assert b.init_record["buffer_transitions"] == 12
    assert b.init_record["changed"]["obs.num_object_points"] == [8, 16]
    s = b.buffer.sample_subsampled(8, np.random.default_rng(0), denser.obs)
    assert s["obs"]["valid"].shape == (8, 32) and s["obs"]["object_mask"][:, :16].all()
    b.run()
    assert b.env_steps == 4 and len(b.buffer) == 16 and b.agent.critic_updates > 0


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


def test_each_primitives_precondition_follows_the_drawn_points():
    """A primitive library's per-point preconditions are drawn with their points."""
    cfg = named_config("cpu-small").obs
    rng = np.random.default_rng(3)
    obs = [_whole(_env_obs(rng)) for _ in range(3)]
    for o in obs:  # primitive 1 holds where x > the object's mean x
        o["primitive_valid"] = np.stack([np.ones(len(o["valid"])), o["points"][:, 0] > 0.5], 1).astype(np.float32)
    buf = ReplayBuffer(8, len(obs[0]["valid"]), fps_sizes=(0, 0), flow="dense", num_primitives=2)
    hs = [buf.add_obs(o) for o in obs]
    for i in range(2):
        first = int(np.flatnonzero((obs[i]["valid"] > 0.5) & (obs[i]["object_mask"] > 0.5))[0])
        buf.add(hs[i], first, np.zeros(3, np.float32), -1.0, False, hs[i + 1], primitive=1)
    s = buf.sample_subsampled(6, np.random.default_rng(0), cfg)
    pv, pts, real = s["obs"]["primitive_valid"], s["obs"]["points"], s["obs"]["valid"] > 0.5
    assert pv.shape == (6, 64, 2) and (s["primitive"] == 1).all()
    np.testing.assert_array_equal(pv[..., 0], real)
    np.testing.assert_array_equal(pv[..., 1] > 0.5, real & (pts[..., 0] > 0.5))
