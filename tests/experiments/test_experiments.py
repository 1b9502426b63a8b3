"""Experiment grids: loading, the paper's table layout, and a tiny grid end to end through Ray."""

import json
from pathlib import Path

import pytest
import yaml

from hacman_drake import REPO_ROOT
from hacman_drake.experiments.grid import Grid, load_grid
from hacman_drake.experiments.tables import write_tables
from hacman_drake.experiments.trial import trial_dir

TINY = dict(name="tiny", methods=["hacman", "greedy"], variants=["toy-planar"], seeds=[0, 1], steps=300,
            config="cpu-small", set=["algo.initial_steps=100", "train.eval_every=100", "train.eval_episodes=5",
                                     "train.checkpoint_every=100", "train.log_every=50"],
            workers=1, cpus_per_trial=1, eval_episodes=10, in_process=True)


def test_grid_rejects_unknown_keys_methods_and_sizes(tmp_path):
    p = tmp_path / "g.yaml"
    p.write_text(yaml.safe_dump({**TINY, "colour": "red"}))
    with pytest.raises(ValueError, match="unknown keys"):
        load_grid(p)
    p.write_text(yaml.safe_dump({**TINY, "methods": ["hacman", "telepathy"]}))
    with pytest.raises(ValueError, match="unknown methods"):
        load_grid(p)
    p.write_text(yaml.safe_dump({**TINY, "steps": 0}))
    with pytest.raises(ValueError, match="positive"):
        load_grid(p)
    assert len(Grid(**TINY).trials()) == 4


def test_tables_have_the_papers_layout(tmp_path):
    grid = Grid(**{**TINY, "methods": ["hacman", "greedy", "no-actor-map"], "variants": ["single-planar", "single-6d"]})
    for spec in grid.trials():
        d = trial_dir(tmp_path, spec)
        d.mkdir(parents=True)
        succ = {"hacman": 0.9, "greedy": 0.5, "no-actor-map": 0.7}[spec.method] + 0.02 * spec.seed
        result = {"method": spec.method, "variant": spec.variant, "seed": spec.seed,
                  "success": {"train": succ}, "progress_csv": str(d / "none.csv")}
        dist = 0.01 * (1 + spec.seed) if spec.method == "hacman" else 0.1
        if spec.method == "greedy":  # a result written before final_distance: read from its eval file
            (d / "eval-train").mkdir()
            (d / "eval-train" / "results.json").write_text(json.dumps({"final_distance": {"mean": dist}}))
        else:
            result["final_distance"] = {"train": dist}
        (d / "result.json").write_text(json.dumps(result))
    paths = write_tables(grid, tmp_path)
    md = paths["md"].read_text()
    table6 = md.split("## Table 6: ablations")[1].split("## ")[0]
    header = table6.strip().splitlines()[0]
    assert header == "| Variant | Ours | Greedy | No Action Map |"
    rows = [line for line in table6.splitlines() if line.startswith("| Single Object")]
    assert [r.split(" |")[0] for r in rows] == ["| Single Object / Planar Goal", "| Single Object / 6D Goal"]
    assert "0.910 ± 0.014 (n=2)" in rows[0] and "0.510 ± 0.014 (n=2)" in rows[0]
    assert "Table 5" not in md  # no baseline in this grid
    distances = md.split("## Final goal distance (m)")[1]
    row = next(line for line in distances.splitlines() if line.startswith("| Single Object / Planar Goal"))
    assert row.split(" | ")[1:] == ["0.015 ± 0.007 (n=2)", "0.100 ± 0.000 (n=2)", "0.100 ± 0.000 (n=2) |"]
    lines = paths["csv"].read_text().splitlines()
    assert lines[0] == "method,variant,split,seeds,mean,std,values,final_distance_mean,final_distance_std"
    assert len(lines) == 1 + 6 and lines[1].endswith(",0.0150,0.0071")


def test_unbuildable_method_fails_before_any_trial():
    grid = Grid(**{**TINY, "methods": ["hacman", "regress-location"], "set": TINY["set"] + ["algo.location_policy=random"]})
    with pytest.raises(ValueError, match="regress-location"):
        grid.check_methods_build()
    Grid(**{**TINY, "methods": ["hacman", "regress-location", "regress-location-state", "no-location",
                                "no-location-state"]}).check_methods_build()


@pytest.mark.slow
def test_tiny_grid_runs_through_ray_and_resumes(tmp_path):
    from hacman_drake.experiments.runner import run_grid

    grid = Grid(**TINY)
    run_grid(grid, tmp_path, num_cpus=2)
    paths = write_tables(grid, tmp_path)
    md = paths["md"].read_text()
    assert "4/4 trials finished" in md
    header = md.split("## Table 6: ablations")[1].strip().splitlines()[0]
    assert header == "| Variant | Ours | Greedy |"
    table6 = md.split("## Table 6: ablations")[1].split("## ")[0]
    assert table6.count("(n=2)") == 2 and paths["png"].stat().st_size > 5000
    distances = md.split("## Final goal distance (m)")[1]
    assert distances.count("(n=2)") == 2  # Ours and Greedy on the toy
    for spec in grid.trials():
        result = json.loads((trial_dir(tmp_path, spec) / "result.json").read_text())
        assert 0.0 <= result["success"]["train"] <= 1.0
        # the trials ran the snapshot Ray made of the checkout, not the checkout itself
        assert not Path(result["code"]["package"]).is_relative_to(REPO_ROOT)
        assert len(result["code"]["commit"]) == 40
    # a rerun resumes: finished trials are not trained again
    before = {s.key: (trial_dir(tmp_path, s) / "result.json").stat().st_mtime for s in grid.trials()}
    run_grid(grid, tmp_path, num_cpus=2)
    assert before == {s.key: (trial_dir(tmp_path, s) / "result.json").stat().st_mtime for s in grid.trials()}
    # a grown grid is a new Tune experiment over the same folders: only the new trial trains
    grown = Grid(**{**TINY, "seeds": [0, 1, 2]})
    run_grid(grown, tmp_path, num_cpus=2)
    assert before == {s.key: (trial_dir(tmp_path, s) / "result.json").stat().st_mtime for s in grid.trials()}
    assert len(list((tmp_path / "trials").glob("*/*/seed*/result.json"))) == 6


def test_trials_get_a_snapshot_of_the_checkout_without_the_grids_output():
    from hacman_drake.experiments.runner import code_snapshot

    env = code_snapshot(REPO_ROOT / "runs" / "exp")
    assert env["working_dir"] == str(REPO_ROOT)
    assert "/runs/exp" in env["excludes"] and ".git" in env["excludes"]
    assert "/models/objects" not in env["excludes"]  # the trials' meshes travel with the code
    outside = code_snapshot(Path("/tmp/exp"))
    assert not any("tmp" in e for e in outside["excludes"])


def test_each_grid_has_its_own_tune_experiment():
    from hacman_drake.experiments.runner import experiment_name

    assert experiment_name(Grid(**TINY)) == experiment_name(Grid(**TINY))
    assert experiment_name(Grid(**TINY)) != experiment_name(Grid(**{**TINY, "seeds": [0, 1, 2]}))


def test_shipped_grid_files_load():
    from pathlib import Path

    grids = sorted((Path(__file__).parents[2] / "scripts" / "grids").glob("*.yaml"))
    assert len(grids) >= 4
    for path in grids:
        grid = load_grid(path)
        assert grid.trials()


@pytest.mark.slow
def test_tiny_grid_with_baselines_runs_through_ray(tmp_path):
    """The baselines run through the same trial (train --ablation, then eval of its checkpoint) and
    land in Table 5 beside HACMan."""
    from hacman_drake.experiments.runner import run_grid

    grid = Grid(**{**TINY, "name": "tiny-baselines", "methods": ["hacman", "regress-location-state",
                                                                  "no-location-state"], "seeds": [0]})
    run_grid(grid, tmp_path, num_cpus=2)
    md = write_tables(grid, tmp_path)["md"].read_text()
    assert "3/3 trials finished" in md
    header = next(line for line in md.split("## Table 5")[1].splitlines() if line.startswith("| Variant"))
    assert sorted(header.strip("| ").split(" | ")) == sorted(
        ["Variant", "Ours", "No Contact Location (State)", "Regress Contact Location (State)"])
    for spec in grid.trials():
        result = json.loads((trial_dir(tmp_path, spec) / "result.json").read_text())
        assert 0.0 <= result["success"]["train"] <= 1.0


def test_appendix_c_grids_build_and_tabulate(tmp_path):
    """The App. C options are methods of the same learner: their configs build, the 30-step grid
    passes its episode length to the env, and the table has an Appendix C section."""
    from pathlib import Path

    from hacman_drake.experiments.methods import METHODS
    from hacman_drake.learning.configs import ABLATIONS, apply_overrides, named_config

    root = Path(__file__).parents[2] / "scripts" / "grids"
    motion = load_grid(root / "paper_appendix_c_motion.yaml")
    motion.check_methods_build()
    widths = {m: apply_overrides(named_config("paper"), ABLATIONS.get(METHODS[m].ablation, [])).action.layout.motion_dim
              for m in motion.methods}
    assert widths == {"hacman": 3, "6d-motion": 6, "6d-contact": 6, "contact-offset": 6, "push-poke": 3,
                      "regress-location": 3, "regress-location-6d-motion": 6}
    assert load_grid(root / "paper_appendix_c_longer_episodes.yaml").env_opts == {"max_steps": 30}
    load_grid(root / "appendix_c_single_6d_reduced.yaml").check_methods_build()
    grid = Grid(**{**TINY, "methods": ["hacman", "6d-motion"]})
    for spec in grid.trials():
        d = trial_dir(tmp_path, spec)
        d.mkdir(parents=True)
        (d / "result.json").write_text(json.dumps({"method": spec.method, "variant": spec.variant, "seed": spec.seed,
                                                   "success": {"train": 0.5}, "progress_csv": str(d / "none.csv")}))
    md = write_tables(grid, tmp_path)["md"].read_text()
    assert md.split("## Appendix C: motion parameters")[1].strip().splitlines()[0] == "| Variant | Ours | + 6D Motion |"


def test_an_experiment_folder_can_move(tmp_path):
    """Trials record paths relative to their folder, so tables and curves work from a copy (a run
    under runs/ shipped to models/experiments/)."""
    import shutil

    grid = Grid(**TINY)
    for spec in grid.trials():
        d = trial_dir(tmp_path / "runs", spec)
        (d / "run").mkdir(parents=True)
        (d / "run" / "progress.csv").write_text("step,train_success,eval_success\n100,0.1,0.2\n200,0.3,0.5\n")
        (d / "result.json").write_text(json.dumps({"method": spec.method, "variant": spec.variant, "seed": spec.seed,
                                                   "checkpoint": "run/checkpoints/ckpt-000000300",
                                                   "success": {"train": 0.5}, "progress_csv": "run/progress.csv"}))
    shutil.copytree(tmp_path / "runs", tmp_path / "shipped")
    shutil.rmtree(tmp_path / "runs")
    paths = write_tables(grid, tmp_path / "shipped")
    assert "4/4 trials finished" in paths["md"].read_text()
    assert paths["png"] is not None and paths["png"].stat().st_size > 5000  # the curves were found
