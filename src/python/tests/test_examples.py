"""The examples in examples/, each run end to end on a tiny budget."""

import importlib.util
import json
import subprocess

import pytest


def load_example(repo, name):
    spec = importlib.util.spec_from_file_location(name, repo / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_td3_on_the_vector_env_then_compared(repo, tmp_path, capsys, cli):
    td3 = load_example(repo, "td3_vector_env")
    saved = tmp_path / "actor.safetensors"
    rows = td3.main(["--total-steps", "1600", "--num-envs", "8", "--learning-starts", "800", "--batch-size", "32",
                     "--eval-tracks", "1", "--save", str(saved)])
    assert [r.split("|")[1].strip() for r in rows] == ["td3 (python)", "pure_pursuit", "stanley", "mpc"]
    assert "mean return" in capsys.readouterr().out
    # The saved actor is a policy file the C++ commands drive, with the
    # metrics the example measured in Python (the same network in float32).
    out = tmp_path / "eval"
    run = subprocess.run([cli, "eval", "--policy", str(saved), "--tracks", "1", "--out", str(out)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    from_cli = json.loads((out / "results.json").read_text())["tracks"][0]
    td3_row = [float(x) for x in rows[0].split("|")[3:7]]  # avg cte, max cte, avg |dv|, % of path
    assert abs(from_cli["avg_cte"] - td3_row[0]) < 2e-3 and abs(from_cli["completion_pct"] - td3_row[3]) < 0.2


def test_evaluate_from_python(repo, tmp_path):
    example = load_example(repo, "evaluate_from_python")
    tracks, summary = example.main(["--tracks", "1", "--out", str(tmp_path)])
    assert list(summary.index) == ["ddpg", "pure_pursuit", "stanley", "mpc"]
    assert len(tracks) == 4 and (tracks["seed"] == 10**12).all()
    assert (tmp_path / "test_tracks.csv").exists()
    png = (tmp_path / "user_path.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    # A user path file works the same way.
    csv = tmp_path / "path.csv"
    example.s_curve_path().to_csv(csv)
    example.main(["--tracks", "1", "--path", str(csv), "--out", str(tmp_path / "b")])
    assert (tmp_path / "b" / "user_path.png").exists()
