"""pip install of the pathfollow Python package from a clone, offline:

    python3 -m venv --system-site-packages venv
    venv/bin/pip install --no-build-isolation .

The extension pathfollow._core is built by the project's CMake (target
_core, Debian's pybind11-dev), the package files come from
src/python/pathfollow. docs/python.md, "Install"."""

import os
import pathlib
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent
VERSION = re.search(r"project\(pathfollow .*VERSION ([\d.]+)\)", (ROOT / "CMakeLists.txt").read_text()).group(1)


class CMakeBuild(build_ext):
    """Configures the project in the build folder and builds only _core."""

    def build_extension(self, ext):
        build_dir = pathlib.Path(self.build_temp).resolve() / "cmake"
        build_dir.mkdir(parents=True, exist_ok=True)
        configure = ["cmake", str(ROOT), "-DCMAKE_BUILD_TYPE=Release", f"-DPython3_EXECUTABLE={sys.executable}",
                     "-DPATHFOLLOW_BUILD_TESTS=OFF", "-DPATHFOLLOW_BUILD_BENCH=OFF"]
        if shutil.which("ccache"):
            configure.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        subprocess.check_call(configure, cwd=build_dir)
        jobs = os.environ.get("PATHFOLLOW_BUILD_JOBS", str(os.cpu_count() or 1))
        subprocess.check_call(["cmake", "--build", ".", "--target", "_core", "-j", jobs], cwd=build_dir)
        built = next((build_dir / "python" / "pathfollow").glob("_core*.so"))
        dest = pathlib.Path(self.get_ext_fullpath(ext.name))
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, dest)


setup(
    name="pathfollow",
    version=VERSION,
    description="Path following for a simulated car: a Gymnasium-style environment, a fast vector environment, "
                "classical controllers, DDPG policies and their evaluation, in C++",
    packages=["pathfollow"],
    package_dir={"pathfollow": "src/python/pathfollow"},
    ext_modules=[Extension("pathfollow._core", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.9",
    install_requires=["numpy"],
    extras_require={"gymnasium": ["gymnasium>=1.0"]},
    zip_safe=False,
)
