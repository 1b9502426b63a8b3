"""scripts/compare_curves.py: two runs' progress rows averaged in equal-step windows, side by side."""

import csv
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[2] / "scripts"))
import compare_curves  # noqa: E402

FIELDS = ["step", "train_success", "train_final_distance", "q_mean", "eval_success"]


def _progress(path: Path, rows: list[tuple]) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(FIELDS)
        w.writerows(rows)
    return path


def test_windows_average_the_rows_inside_them_and_stop_at_the_shorter_run(tmp_path, capsys):
    a = _progress(tmp_path / "a.csv", [(s, 0.1 * (s > 200), 0.2, -1.0, "" if s != 400 else 0.5)
                                       for s in range(100, 601, 100)])
    b = _progress(tmp_path / "b.csv", [(s, 0.3, 0.1, "", "") for s in range(100, 401, 100)])
    rows = compare_curves.read_progress(a)
    assert compare_curves.windowed(rows, "train_success", 200, 600) == [(200, 0.0), (400, 0.1), (600, 0.1)]
    assert compare_curves.windowed(compare_curves.read_progress(b), "q_mean", 200, 400) == []  # empty cells skipped
    assert compare_curves.main([str(a), str(b), "--labels", "A", "B", "--window", "200",
                                "--out", str(tmp_path / "c.png")]) == 0
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert [line.split("|")[0].strip() for line in lines] == ["0-200", "200-400"]  # until the shorter run's 400
    assert "0.300" in lines[1] and "400: 0.50 / nan" in out
    assert (tmp_path / "c.png").stat().st_size > 0
