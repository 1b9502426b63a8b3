"""Location selection: argmax and softmax+epsilon over valid object points only."""

import math

import numpy as np

from hacman_drake.learning.location_policy import choose_points

Q = np.array([[-1.0, -1.1, 50.0, 40.0]])
CAND = np.array([[True, True, False, False]])  # a background point and a padded point carry huge Q


def test_greedy_is_argmax_over_candidates():
    assert choose_points(Q, CAND, "greedy", 0.1, 0.1, np.random.default_rng(0)).tolist() == [0]


def test_explore_frequencies_match_softmax_plus_epsilon_and_skip_background():
    rng = np.random.default_rng(0)
    picks = np.array([choose_points(Q, CAND, "explore", 0.1, 0.1, rng)[0] for _ in range(4000)])
    assert set(picks.tolist()) <= {0, 1}
    e = math.exp(-1.0)
    p0 = 0.9 * (1 / (1 + e)) + 0.1 * 0.5
    assert abs((picks == 0).mean() - p0) < 0.03


def test_uniform_mode():
    rng = np.random.default_rng(1)
    picks = np.array([choose_points(Q, CAND, "uniform", 0.1, 0.0, rng)[0] for _ in range(2000)])
    assert set(picks.tolist()) == {0, 1} and abs((picks == 0).mean() - 0.5) < 0.05
