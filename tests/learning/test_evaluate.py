"""Wilson interval and the evaluation summary."""

import numpy as np
import pytest

from hacman_drake.learning.evaluate import paired_comparison, summarize, wilson_interval


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-3) and hi == pytest.approx(0.5962, abs=1e-3)
    lo, hi = wilson_interval(100, 100)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(0.9630, abs=1e-3)
    assert wilson_interval(0, 10)[0] == 0.0


def test_summary_per_category():
    recs = [{"success": True, "goal_distance": 0.01, "return": -0.1, "length": 2, "category": "box"},
            {"success": False, "goal_distance": 0.10, "return": -1.0, "length": 10, "category": "box"},
            {"success": True, "goal_distance": 0.02, "return": -0.2, "length": 3, "category": "mug"}]
    s = summarize(recs)
    assert s["success_rate"] == pytest.approx(2 / 3)
    assert s["per_category"]["box"]["success_rate"] == 0.5 and s["per_category"]["mug"]["episodes"] == 1
    assert s["final_distance"]["median"] == pytest.approx(0.02)


def _toy_eval(cfg, agent_seed: int, episodes: int = 7, envs: int = 3, seed: int = 5):
    from hacman_drake.learning.agents import make_agent, make_policy
    from hacman_drake.learning.collect import InProcessCollector
    from hacman_drake.learning.evaluate import run_episodes

    policy = make_policy(make_agent(cfg, seed=agent_seed), cfg)
    col = InProcessCollector("toy-planar", envs, seed=seed)
    try:
        return run_episodes(policy, col, cfg.obs, episodes, np.random.default_rng(seed))
    finally:
        col.close()


def test_two_policies_evaluated_on_one_seed_face_the_same_episodes(tiny_cfg):
    """Episode k of env i is the same start and goal whatever the policy does, so two checkpoints'
    evals pair up episode by episode (their episodes end at different times and interleave
    differently; records come back ordered by env and episode)."""
    a, b = _toy_eval(tiny_cfg, agent_seed=0), _toy_eval(tiny_cfg, agent_seed=1)
    assert [(r["env"], r["episode"]) for r in a] == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (2, 0), (2, 1)]
    assert [(r["env"], r["episode"]) for r in b] == [(r["env"], r["episode"]) for r in a]
    assert [r["start_distance"] for r in a] == pytest.approx([r["start_distance"] for r in b], abs=1e-9)
    assert len({round(r["start_distance"], 6) for r in a}) == 7  # distinct episodes
    assert [r["length"] for r in a] != [r["length"] for r in b]  # the policies do act differently
    c = paired_comparison(a, b)
    assert c["episodes"] == 7 and c["both"] + c["a_only"] + c["b_only"] + c["neither"] == 7
    assert 0.0 < c["mcnemar_p"] <= 1.0


@pytest.mark.parametrize("processes", [False, True])
def test_a_collector_evaluated_twice_runs_the_same_episodes_again(tiny_cfg, processes):
    """The trainer evaluates on one collector every eval_every steps: each evaluation restarts
    the envs' seeded streams, so its curve's points are the same episodes as a fresh eval's."""
    from hacman_drake.learning.agents import make_agent, make_policy
    from hacman_drake.learning.collect import make_collector
    from hacman_drake.learning.evaluate import run_episodes

    policy = make_policy(make_agent(tiny_cfg, seed=0), tiny_cfg)
    col = make_collector("toy-planar", 2, seed=5, processes=processes)
    try:
        runs = [run_episodes(policy, col, tiny_cfg.obs, k, np.random.default_rng(9)) for k in (5, 3, 3)][1:]
    finally:
        col.close()
    fresh = _toy_eval(tiny_cfg, agent_seed=0, episodes=3, envs=2, seed=5)
    key = lambda rs: [(r["env"], r["episode"], round(r["start_distance"], 9)) for r in rs]  # noqa: E731
    assert key(runs[0]) == key(runs[1]) == key(fresh)
    assert [r["length"] for r in runs[0]] == [r["length"] for r in runs[1]]
    assert paired_comparison(runs[0], fresh)["episodes"] == 3


def test_evals_of_different_episodes_are_refused():
    ep = lambda env, k, d: {"env": env, "episode": k, "start_distance": d, "object": "cube", "success": True}  # noqa: E731
    a = [ep(0, 0, 0.10), ep(0, 1, 0.20)]
    with pytest.raises(ValueError, match="different episodes"):
        paired_comparison(a, a[:1])
    with pytest.raises(ValueError, match="not the same episodes"):
        paired_comparison(a, [ep(0, 0, 0.10), ep(0, 1, 0.25)])
    with pytest.raises(ValueError, match="cannot be paired"):
        paired_comparison([{"success": True}], [{"success": False}])
    assert paired_comparison(a, [ep(0, 0, 0.10), {**ep(0, 1, 0.20), "success": False}])["a_only"] == 1


def test_compare_command_pairs_two_eval_folders(tmp_path, capsys):
    import json

    from hacman_drake.cli import main

    ep = lambda k, ok: {"env": 0, "episode": k, "start_distance": 0.1 + k, "object": "cube", "success": ok}  # noqa: E731
    for name, oks in (("a", [True, True, False]), ("b", [False, True, False])):
        (tmp_path / name).mkdir()
        (tmp_path / name / "episodes.json").write_text(json.dumps([ep(k, ok) for k, ok in enumerate(oks)]))
        (tmp_path / name / "results.json").write_text(json.dumps({"seed": 3, "workers": 1}))
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "2/3" in out and "1/3" in out and "A only 1, B only 0" in out
    (tmp_path / "b" / "results.json").write_text(json.dumps({"seed": 4, "workers": 1}))
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 2
    assert "differ in seed" in capsys.readouterr().err


def test_compare_pools_several_pairs_of_evals(tmp_path, capsys):
    """One pair per seed; the pooled line sums the pairs' counts and tests their discordant pairs."""
    import json

    from hacman_drake.cli import main

    ep = lambda k, ok: {"env": 0, "episode": k, "start_distance": 0.1 + k, "object": "cube", "success": ok}  # noqa: E731
    runs = {"a1": [True, False, False], "b1": [True, True, True], "a2": [False, True], "b2": [True, True]}
    for name, oks in runs.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "episodes.json").write_text(json.dumps([ep(k, ok) for k, ok in enumerate(oks)]))
        (tmp_path / name / "results.json").write_text(json.dumps({"seed": int(name[1]), "workers": 1}))
    assert main(["compare", *(str(tmp_path / n) for n in ("a1", "b1", "a2", "b2"))]) == 0
    out = capsys.readouterr().out
    pooled = out.split("pooled over 2 pairs:")[1]
    assert "A: 2/5" in pooled and "B: 5/5" in pooled and "A only 0, B only 3" in pooled and "p = 0.25" in pooled
    assert main(["compare", str(tmp_path / "a1"), str(tmp_path / "b1"), str(tmp_path / "a2")]) == 2
    assert "in pairs" in capsys.readouterr().err


def test_success_within_k_steps_counts_episodes_solved_by_step_k(tmp_path):
    from hacman_drake.learning.evaluate import success_within_steps, write_report

    recs = [{"success": True, "length": 2, "goal_distance": 0.01}, {"success": True, "length": 12, "goal_distance": 0.02},
            {"success": False, "length": 30, "goal_distance": 0.09}, {"success": True, "length": 5, "goal_distance": 0.02}]
    within = success_within_steps(recs, 30)
    assert len(within) == 30 and within[0] == 0.0 and within[1] == 0.25
    assert within[9] == 0.5 and within[29] == 0.75  # 10 steps: two of the four; 30: three
    summary = {**summarize(recs), "success_within_steps": within}
    write_report(recs, summary, tmp_path)
    assert (tmp_path / "success_within_steps.png").stat().st_size > 5000


def test_each_episode_starts_from_the_same_subsample_whatever_came_before(tiny_cfg, monkeypatch):
    """Two policies that end their episodes at different steps still see the same learner subsample
    of each episode's first observation: the draws come from a generator per episode, not one per
    env that runs on (which paired only the episodes before the first difference in length)."""
    import hacman_drake.learning.evaluate as evaluate

    seen: list[dict] = []
    real = evaluate.to_learner_obs

    def recording(obs, cfg, rng):
        out = real(obs, cfg, rng)
        seen[-1][np.asarray(obs["points"]).tobytes()] = out["index"].tobytes()
        return out

    monkeypatch.setattr(evaluate, "to_learner_obs", recording)
    runs = []
    for agent_seed in (0, 1):
        seen.append({})
        runs.append(_toy_eval(tiny_cfg, agent_seed=agent_seed, episodes=8, envs=2))
    assert [r["length"] for r in runs[0]] != [r["length"] for r in runs[1]]
    common = seen[0].keys() & seen[1].keys()  # the episodes' first observations (same starts)
    assert len(common) >= 8
    assert all(seen[0][k] == seen[1][k] for k in common)
