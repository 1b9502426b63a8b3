"""A new user's first hour: gymnasium registration, the README's Python example, a clean checkout."""

import os
import re
import shutil
import subprocess
import sys

import pytest

from hacman_drake import REPO_ROOT

ENV = {**os.environ, "PYTHONPATH": str(REPO_ROOT), "OMP_NUM_THREADS": "1"}


def _python(code: str, **kw) -> subprocess.CompletedProcess:
    """A fresh interpreter, so nothing this test session imported registers the env for it."""
    return subprocess.run([sys.executable, "-W", "error::UserWarning", "-c", code], env=ENV, cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=300, **kw)


def test_gymnasium_make_after_a_plain_import():
    res = _python("import gymnasium, hacman_drake\n"
                  "env = gymnasium.make('hacman_drake/PoseAlignment-v0')\n"
                  "obs, info = env.reset(seed=0)\n"
                  "print(env.observation_space.contains(obs), info['object_name'])\n")
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["True", "cube"]


def test_readme_python_example_runs():
    text = (REPO_ROOT / "README.md").read_text()
    blocks = [b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "gym.make(" in b]
    assert len(blocks) == 1
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 12  # "a 10-line example"
    res = _python(code)
    assert res.returncode == 0, res.stderr
    assert re.fullmatch(r"success (True|False) after \d+ steps, [\d.]+ cm from the goal\n", res.stdout)


def _git_status() -> str:
    return subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=REPO_ROOT,
                          capture_output=True, text=True, check=True).stdout


@pytest.mark.skipif(not (REPO_ROOT / ".git").exists(), reason="not a git checkout")
def test_commands_without_out_leave_the_checkout_clean():
    """eval used to write beside the checkpoint in models/, crosscheck to rewrite models/crosscheck."""
    runs = REPO_ROOT / "runs"
    created = [runs / "eval-toy-planar-toy-planar-train", runs / "crosscheck"]
    existed = {p: p.exists() for p in created}
    before = _git_status()
    try:
        for argv in (["eval", "--checkpoint", "models/checkpoints/toy-planar", "--episodes", "2", "--workers", "1",
                      "--in-process", "--device", "cpu"],
                     ["crosscheck", "--episodes", "1"]):
            res = subprocess.run([sys.executable, "-m", "hacman_drake.cli", *argv], env=ENV, cwd=REPO_ROOT,
                                 capture_output=True, text=True, timeout=300)
            assert res.returncode == 0, res.stderr
        assert _git_status() == before
        assert all(p.is_dir() for p in created)
    finally:
        for p, was_there in existed.items():
            if not was_there:
                shutil.rmtree(p, ignore_errors=True)
        if runs.is_dir() and not any(runs.iterdir()):
            runs.rmdir()
