"""pip install of the pathfollow Python package from a clone, offline:

    python3 -m venv --system-site-packages venv
    venv/bin/pip install --no-build-isolation .

The extension pathfollow._core is built by the project's CMake (target
_core, Debian's pybind11-dev), its progress lines shown on the terminal;
the package files come from src/python/pathfollow, the shipped policies
from models/, and the wheel has a `pathfollow` command. docs/python.md,
"Install"."""

import os
import pathlib
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

ROOT = pathlib.Path(__file__).resolve().parent
VERSION = re.search(r"project\(pathfollow .*VERSION ([\d.]+)\)", (ROOT / "CMakeLists.txt").read_text()).group(1)


# A line of CMake's or make's progress ("[ 42%] Building CXX object ...").
PROGRESS_LINE = re.compile(rb"^\[\s*\d+%\]")


def progress_terminal():
    """Where the build's progress goes besides pip's captured output: the
    file PATHFOLLOW_BUILD_PROGRESS names ("0" or "": nowhere), else the
    terminal (/dev/tty) if the process has one. pip shows a build backend's
    own output only with -v, so this is how `pip install .` shows progress."""
    target = os.environ.get("PATHFOLLOW_BUILD_PROGRESS", "/dev/tty")
    if target in ("", "0"):
        return None
    try:
        return open(target, "ab", buffering=0)
    except OSError:  # no controlling terminal (CI, a detached job)
        return None


def run_streaming(command, cwd, terminal):
    """Runs `command`, copying its output to stdout (which pip keeps for -v
    and for a failure's log) and its progress lines to `terminal`; raises
    CalledProcessError on failure, as subprocess.check_call does."""
    with subprocess.Popen(command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT) as proc:
        for line in proc.stdout:
            sys.stdout.buffer.write(line)
            sys.stdout.flush()
            if terminal is not None and PROGRESS_LINE.match(line):
                terminal.write(b"pathfollow build: " + line.rstrip(b"\r\n") + b"\n")
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, command)


class CMakeBuild(build_ext):
    """Configures the project in the build folder and builds only _core.
    PATHFOLLOW_BUILD_DIR names a configured CMake build folder to build in
    instead (e.g. the clone's build/, so that nothing is compiled twice)."""

    def build_extension(self, ext):
        given = os.environ.get("PATHFOLLOW_BUILD_DIR", "")
        build_dir = pathlib.Path(given).resolve() if given else pathlib.Path(self.build_temp).resolve() / "cmake"
        build_dir.mkdir(parents=True, exist_ok=True)
        terminal = progress_terminal()
        try:
            if not (given and (build_dir / "CMakeCache.txt").exists()):
                configure = ["cmake", str(ROOT), "-DCMAKE_BUILD_TYPE=Release", f"-DPython3_EXECUTABLE={sys.executable}",
                             "-DPATHFOLLOW_BUILD_TESTS=OFF", "-DPATHFOLLOW_BUILD_BENCH=OFF"]
                if shutil.which("ccache"):
                    configure.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
                run_streaming(configure, build_dir, terminal)
            jobs = os.environ.get("PATHFOLLOW_BUILD_JOBS", str(os.cpu_count() or 1))
            run_streaming(["cmake", "--build", ".", "--target", "_core", "-j", jobs], build_dir, terminal)
        finally:
            if terminal is not None:
                terminal.close()
        built = next((build_dir / "python" / "pathfollow").glob("_core*.so"))
        dest = pathlib.Path(self.get_ext_fullpath(ext.name))
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, dest)


class BuildPyWithModels(build_py):
    """The package's files and the shipped policies (models/*/policy.safetensors)
    as package data: load_policy("default") and the other names."""

    def run(self):
        super().run()
        for policy in sorted((ROOT / "models").glob("*/policy.safetensors")):
            dest = pathlib.Path(self.build_lib) / "pathfollow" / "models" / policy.parent.name / policy.name
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(policy, dest)


if __name__ == "__main__":  # pip's build backend runs this file as __main__; the tests import it
    setup(
        name="pathfollow",
        version=VERSION,
        description="Path following for a simulated car: a Gymnasium-style environment, a fast vector environment, "
                    "classical controllers, DDPG policies and their evaluation, in C++",
        packages=["pathfollow"],
        package_dir={"pathfollow": "src/python/pathfollow"},
        ext_modules=[Extension("pathfollow._core", sources=[])],
        cmdclass={"build_ext": CMakeBuild, "build_py": BuildPyWithModels},
        entry_points={"console_scripts": ["pathfollow = pathfollow.__main__:main"]},
        python_requires=">=3.9",
        install_requires=["numpy"],
        extras_require={"gymnasium": ["gymnasium>=1.0"]},
        zip_safe=False,
    )
