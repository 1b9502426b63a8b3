"""Compact replay buffer: round trip, no duplicated next observations, overwritten slots never
sampled, memory at the paper's 800 points, and checkpoints of the filled part only."""

import os

import numpy as np
import pytest
import torch

from hacman_drake.learning.configs import Config, named_config
from hacman_drake.learning.pointnet2 import fps_indices, fps_sizes
from hacman_drake.learning.replay_buffer import ReplayBuffer


def _rot(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _obs(rng, n_obj=10, n_bg=6, tag=0.0):
    """A learner observation as the envs make it: object points first, a rigid goal flow on them
    (f = T p - p, zero on the background), a few padded slots; rounded to float16 as to_learner_obs does."""
    n = n_obj + n_bg
    pts = np.zeros((n, 3), np.float32)
    k_obj, k_bg = n_obj - 1, n_bg - 2  # one object and two background slots padded
    pts[:k_obj] = rng.uniform(-0.03, 0.03, (k_obj, 3)) + [0.1 + tag, -0.05, 0.03]
    pts[n_obj:n_obj + k_bg, :2] = rng.uniform(-0.3, 0.3, (k_bg, 2))
    pts[n_obj:n_obj + k_bg, 2] = rng.uniform(0.0, 0.2, k_bg)
    mask = np.zeros(n, np.float32)
    mask[:k_obj] = 1
    valid = np.zeros(n, np.float32)
    valid[:k_obj] = 1
    valid[n_obj:n_obj + k_bg] = 1
    flow = np.zeros((n, 3), np.float32)
    flow[:k_obj] = pts[:k_obj] @ _rot(rng).T + rng.uniform(-0.2, 0.2, 3) - pts[:k_obj]
    return {"points": pts.astype(np.float16).astype(np.float32), "flow": flow.astype(np.float16).astype(np.float32),
            "object_mask": mask, "valid": valid}


def test_round_trip_next_obs_shared_and_policy_sees_stored_values():
    rng = np.random.default_rng(0)
    bb = named_config("cpu-small").network.backbone
    buf = ReplayBuffer(10, 16, backbone=bb)
    o0, o1, o2 = _obs(rng, tag=0), _obs(rng, tag=1), _obs(rng, tag=2)
    given = {k: v.copy() for k, v in o0.items()}
    h0 = buf.add_obs(o0)
    h1 = buf.add_obs(o1)
    buf.add(h0, 3, np.array([0.1, 0.2, 0.3]), -0.5, False, h1)
    h2 = buf.add_obs(o2)
    buf.add(h1, 4, np.array([0.0, 0.0, 1.0]), -0.1, True, h2)
    assert buf.obs_ptr == 3  # three observations for two transitions
    # what the policy acts on (written back by add_obs) is within quantisation of what was given
    v = given["valid"] > 0.5
    obj = v & (given["object_mask"] > 0.5)
    assert np.abs(o0["points"][obj] - given["points"][obj]).max() < 3e-5  # 6 cm object, 11-10 bits
    assert np.abs(o0["points"][v] - given["points"][v]).max() < 4e-4  # 60 cm bin
    assert np.abs(o0["flow"] - given["flow"]).max() < 5e-4 and not o0["flow"][~obj].any()
    assert not o0["points"][~v].any()
    # ... and exactly what the learner replays, plan included
    s = buf.sample(32, np.random.default_rng(1))
    first = s["point"] == 3
    for key in ("points", "flow", "object_mask", "valid", "fps1", "fps2"):
        np.testing.assert_array_equal(s["obs"][key][first][0], o0[key])
        np.testing.assert_array_equal(s["next_obs"][key][first][0], o1[key])
        np.testing.assert_array_equal(s["next_obs"][key][~first][0], o2[key])
    # the plan is FPS on the stored points
    i1, i2 = fps_indices(torch.as_tensor(o0["points"][None]), torch.as_tensor(v[None]), bb)
    np.testing.assert_array_equal(o0["fps1"], i1[0].numpy())
    np.testing.assert_array_equal(o0["fps2"], i2[0].numpy())
    assert set(s["terminated"][~first]) == {True} and set(s["reward"][first]) == {np.float32(-0.5)}


def test_non_rigid_flow_is_refused_by_the_rigid_codec_and_kept_by_the_dense_one():
    rng = np.random.default_rng(3)
    o = _obs(rng)
    o["flow"][:5] += rng.normal(0, 0.02, (5, 3)).astype(np.float32)
    with pytest.raises(ValueError, match="not a rigid motion"):
        ReplayBuffer(4, 16).add_obs(dict(o))
    dense = ReplayBuffer(4, 16, flow="dense")
    given = o["flow"].copy()
    dense.add_obs(o)
    assert np.abs(o["flow"] - given).max() < 1e-3


def test_overwritten_observations_are_never_sampled():
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(8, 16, obs_capacity=10)
    h = buf.add_obs(_obs(rng, tag=0))
    for t in range(30):  # every transition's next obs is tagged with its index (x offset)
        nh = buf.add_obs(_obs(rng, tag=t + 1))
        buf.add(h, t, np.zeros(3), -float(t), False, nh)
        h = nh if t % 3 else buf.add_obs(_obs(rng, tag=100))  # episode ends: an extra slot
    s = buf.sample(256, np.random.default_rng(2))
    t = s["point"]
    assert t.min() >= 22  # only the 8 most recent transitions remain
    obj = s["next_obs"]["object_mask"] > 0.5
    x_obj = np.where(obj, s["next_obs"]["points"][..., 0], 0).sum(1) / obj.sum(1)
    np.testing.assert_allclose(x_obj, t + 1.1, atol=0.05)


@pytest.mark.parametrize("name", ["cpu", "paper"])
def test_memory_at_800_points_fits_200k_transitions_in_1gb(name):
    """The paper's observation (400+400 points), plan included: <= 1 GB for 200k transitions,
    counting every array allocated (the 1.25x observation ring too), not only the filled part."""
    cfg = named_config(name) if name != "paper" else Config()
    sizes = fps_sizes(800, cfg.network.backbone)
    per = ReplayBuffer(4, 800, fps_sizes=sizes).bytes_per_transition(mean_episode_length=10)
    assert per < 5_000  # was 11.3 kB (float16 xyz and flow, int16 FPS, int64 slot records)
    assert ReplayBuffer.allocated_bytes_for(200_000, 800, sizes) <= 1e9


def _filled(buf, rng, steps, n_obj, n_bg):
    h = buf.add_obs(_obs(rng, n_obj, n_bg))
    for t in range(steps):
        nh = buf.add_obs(_obs(rng, n_obj, n_bg))
        buf.add(h, t % n_obj, np.ones(3) * t, -t, t % 7 == 6, nh)
        h = nh if t % 7 != 6 else buf.add_obs(_obs(rng, n_obj, n_bg))
    return buf


def test_save_stores_only_the_filled_part_and_loads_back(tmp_path):
    """A checkpoint after 400 steps of a 200k buffer at 800 points is ~2 MB, not the full capacity."""
    rng = np.random.default_rng(0)
    bb = named_config("cpu").network.backbone
    buf = _filled(ReplayBuffer(200_000, 800, backbone=bb), rng, 400, 400, 400)
    path = tmp_path / "b.npz"
    buf.save(str(path))
    size = os.path.getsize(path)
    assert size < 500 * buf.bytes_per_transition() + 100_000  # ~400 transitions' worth
    assert buf.allocated_bytes() > 300 * size
    other = ReplayBuffer.load(str(path), backbone=bb)
    a, b = buf.sample(64, np.random.default_rng(5)), other.sample(64, np.random.default_rng(5))
    for key in ("points", "flow", "valid", "fps1"):
        np.testing.assert_array_equal(a["obs"][key], b["obs"][key])
        np.testing.assert_array_equal(a["next_obs"][key], b["next_obs"][key])
    np.testing.assert_array_equal(a["motion"], b["motion"])
    assert (other.ptr, other.size, other.obs_ptr, other.obs_count) == (buf.ptr, buf.size, buf.obs_ptr, buf.obs_count)


def test_save_load_after_both_rings_wrapped(tmp_path):
    rng = np.random.default_rng(1)
    buf = _filled(ReplayBuffer(5, 16, obs_capacity=7), rng, 23, 10, 6)
    buf.save(str(tmp_path / "b.npz"))
    other = ReplayBuffer.load(str(tmp_path / "b.npz"))
    a, b = buf.sample(20, np.random.default_rng(5)), other.sample(20, np.random.default_rng(5))
    np.testing.assert_array_equal(a["obs"]["points"], b["obs"]["points"])
    np.testing.assert_array_equal(a["reward"], b["reward"])
    assert (other.ptr, other.size, other.obs_ptr) == (buf.ptr, buf.size, buf.obs_ptr)


def test_old_format_buffer_is_refused_clearly(tmp_path):
    path = tmp_path / "old.npz"
    np.savez(path, meta=np.array([5, 16, 70, 0, 0, 0, 0, 0], np.int64))
    with pytest.raises(ValueError, match="format"):
        ReplayBuffer.load(str(path))


def test_training_checkpoint_holds_only_the_filled_buffer(tmp_path, tiny_cfg):
    """Issue 10: a checkpoint stored the whole buffer at capacity. 40 steps of a 200k buffer now
    write ~40 transitions' worth, and resume gets them back."""
    from hacman_drake.learning.configs import apply_overrides
    from hacman_drake.learning.train import RunOptions, Trainer

    cfg = apply_overrides(tiny_cfg, ["train.buffer_size=200000"])
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "run", total_steps=40, num_workers=2,
                      processes=False, progress=False, tensorboard=False)
    tr = Trainer(cfg, opts)
    tr.run()
    (path,) = (tmp_path / "run" / "checkpoints").glob("ckpt-*/buffer.npz")
    assert os.path.getsize(path) < 100 * tr.buffer.bytes_per_transition() + 20_000
    assert tr.buffer.allocated_bytes() > 100 * os.path.getsize(path)
    back = Trainer(cfg, RunOptions(**{**opts.__dict__, "total_steps": 80}), resume=True).buffer
    assert (back.size, back.obs_count) == (tr.buffer.size, tr.buffer.obs_count) and back.size >= 40
