"""`run` and `demo` report what `eval` reports in one line: a bad checkpoint, variant, object or size."""

import pytest

from hacman_drake import REPO_ROOT
from hacman_drake.cli import main


@pytest.fixture
def bad_checkpoint(tmp_path):
    folder = tmp_path / "ckpt"
    folder.mkdir()
    (folder / "weights.pt").write_bytes(b"not a checkpoint")
    return str(folder)


@pytest.mark.parametrize("argv", [
    ["run", "--checkpoint", "{bad}", "--episodes", "1"],
    ["run", "--policy", "scripted", "--variant", "nope"],
    ["run", "--policy", "scripted", "--object", "no_such_object"],
    ["demo", "--policy", "{bad}", "--episodes", "1"],
    ["demo", "--variant", "nope"],
    ["eval", "--checkpoint", "{bad}"],
    ["eval", "--checkpoint", str(REPO_ROOT / "models/checkpoints/toy-planar"), "--variant", "nope"],
    ["experiment", str(REPO_ROOT / "scripts/grids/toy_tiny.yaml"), "--tables-only", "--out", "{tmp}/nothing-here"],
])
def test_one_line_errors(argv, bad_checkpoint, tmp_path, capsys):
    argv = [a.replace("{bad}", bad_checkpoint).replace("{tmp}", str(tmp_path)) for a in argv]
    if argv[0] in ("run", "demo"):
        argv += ["--out", str(tmp_path / "out")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hacman-drake {argv[0]}: ") and "Traceback" not in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("command", ["run", "demo", "eval", "crosscheck"])
def test_zero_episodes_is_a_usage_error(command, capsys):
    argv = [command, "--episodes", "0"] + (["--checkpoint", "x"] if command == "eval" else [])
    with pytest.raises(SystemExit) as err:
        main(argv)
    assert err.value.code == 2 and "--episodes: must be >= 1" in capsys.readouterr().err
