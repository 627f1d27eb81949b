"""`python -m pathfollow` is the pathfollow command: the same output, errors,
exit status and result files as the binary, from the same C++ entry point."""

import json
import os
import subprocess
import sys

import pathfollow
import pathfollow.__main__


def python_m(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "pathfollow", *args], capture_output=True, text=True, cwd=cwd,
                          env=dict(os.environ))


def test_version_and_help_are_the_binarys(cli):
    for args in (["--version"], ["--help"], ["eval", "--help"], ["help"]):
        ours, binary = python_m(*args), subprocess.run([cli, *args], capture_output=True, text=True)
        assert ours.returncode == binary.returncode == 0, args
        assert ours.stdout == binary.stdout and ours.stdout, args


def test_usage_and_core_errors_are_the_binarys(cli, tmp_path):
    for args in (["evl"], ["eval", "--trakcs", "3"], [], ["eval", "--policy", str(tmp_path / "none.safetensors")]):
        ours, binary = python_m(*args), subprocess.run([cli, *args], capture_output=True, text=True)
        assert (ours.returncode, ours.stderr, ours.stdout) == (binary.returncode, binary.stderr, binary.stdout), args
        assert ours.returncode in (1, 2) and ours.stderr.count("\n") == 1 and ours.stderr.startswith("pathfollow: ")


def test_an_evaluation_writes_the_binarys_files(cli, repo, tmp_path):
    policy = str(repo / "models" / "default" / "policy.safetensors")
    runs = {}
    for name, command in (("python", [sys.executable, "-m", "pathfollow"]), ("binary", [cli])):
        out = tmp_path / name
        run = subprocess.run([*command, "eval", "--policy", policy, "--tracks", "2", "--out", str(out)],
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        runs[name] = (run.stdout, out)
    (py_stdout, py_out), (cli_stdout, cli_out) = runs["python"], runs["binary"]
    assert py_stdout.replace(str(py_out), "OUT") == cli_stdout.replace(str(cli_out), "OUT")
    py_json, cli_json = (json.loads((d / "results.json").read_text()) for d in (py_out, cli_out))
    for j in (py_json, cli_json):
        j["provenance"].pop("command")
    assert py_json == cli_json
    for name in ("results.md", "results.csv", "track_01.csv", "config.toml"):
        assert (py_out / name).read_bytes() == (cli_out / name).read_bytes(), name


def test_main_returns_the_status_in_process(capfd):
    """The console script's entry point: the status, Python's handlers kept."""
    import signal
    handler = signal.getsignal(signal.SIGINT)
    assert pathfollow.__main__.main(["--version"]) == 0
    assert capfd.readouterr().out.startswith(f"pathfollow {pathfollow.__version__}\n")
    assert pathfollow.__main__.main(["nonsense"]) == 2
    assert "unknown command 'nonsense'" in capfd.readouterr().err
    assert signal.getsignal(signal.SIGINT) is handler
