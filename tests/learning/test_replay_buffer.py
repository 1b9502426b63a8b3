"""Compact replay buffer: round trip, no duplicated next observations, overwritten slots never sampled."""

import numpy as np

from hacman_drake.learning.replay_buffer import ReplayBuffer


def _obs(rng, n=16, tag=0.0):
    return {"points": rng.normal(size=(n, 3)).astype(np.float32) * 0.1 + tag,
            "flow": rng.normal(size=(n, 3)).astype(np.float32) * 0.05,
            "object_mask": (rng.random(n) > 0.5).astype(np.float32), "valid": (rng.random(n) > 0.1).astype(np.float32),
            "fps1": rng.integers(0, n, 4).astype(np.int16), "fps2": rng.integers(0, 4, 1).astype(np.int16)}


def test_round_trip_and_next_obs_shared():
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(10, 16, fps_sizes=(4, 1))
    o0, o1, o2 = _obs(rng, tag=0), _obs(rng, tag=1), _obs(rng, tag=2)
    h0 = buf.add_obs(o0)
    h1 = buf.add_obs(o1)
    buf.add(h0, 3, np.array([0.1, 0.2, 0.3]), -0.5, False, h1)
    h2 = buf.add_obs(o2)
    buf.add(h1, 4, np.array([0.0, 0.0, 1.0]), -0.1, True, h2)
    assert buf.obs_ptr == 3  # three observations for two transitions
    s = buf.sample(32, np.random.default_rng(1))
    first = s["point"] == 3
    np.testing.assert_allclose(s["obs"]["points"][first][0], o0["points"], atol=1e-3)
    np.testing.assert_allclose(s["next_obs"]["points"][first][0], o1["points"], atol=1e-3)
    np.testing.assert_array_equal(s["obs"]["object_mask"][first][0], o0["object_mask"])
    np.testing.assert_array_equal(s["next_obs"]["valid"][~first][0], o2["valid"])
    np.testing.assert_array_equal(s["obs"]["fps1"][first][0], o0["fps1"])
    assert set(s["terminated"][~first]) == {True} and set(s["reward"][first]) == {np.float32(-0.5)}


def test_overwritten_observations_are_never_sampled():
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(8, 16, obs_capacity=10)
    h = buf.add_obs(_obs(rng, tag=0))
    for t in range(30):  # every transition's next obs is tagged with its index
        nh = buf.add_obs(_obs(rng, tag=t + 1))
        buf.add(h, t, np.zeros(3), -float(t), False, nh)
        h = nh if t % 3 else buf.add_obs(_obs(rng, tag=100))  # episode ends: an extra slot
    s = buf.sample(256, np.random.default_rng(2))
    t = s["point"]
    assert t.min() >= 22  # only the 8 most recent transitions remain
    np.testing.assert_allclose(s["next_obs"]["points"].mean(axis=(1, 2)), t + 1, atol=0.1)


def test_bytes_per_transition_paper_size_fits_200k_in_8gb():
    buf = ReplayBuffer(4, 800, fps_sizes=(160, 40))
    per = buf.bytes_per_transition(mean_episode_length=10)
    assert per < 12_000
    assert per * 200_000 < 8e9


def test_save_load(tmp_path):
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(5, 16, fps_sizes=(4, 1))
    h = buf.add_obs(_obs(rng))
    for t in range(7):
        nh = buf.add_obs(_obs(rng))
        buf.add(h, t, np.ones(3) * t, -t, t == 6, nh)
        h = nh
    buf.save(str(tmp_path / "b.npz"))
    other = ReplayBuffer.load(str(tmp_path / "b.npz"))
    a, b = buf.sample(20, np.random.default_rng(5)), other.sample(20, np.random.default_rng(5))
    np.testing.assert_array_equal(a["obs"]["points"], b["obs"]["points"])
    np.testing.assert_array_equal(a["motion"], b["motion"])
    assert (other.ptr, other.size, other.obs_ptr) == (buf.ptr, buf.size, buf.obs_ptr)
