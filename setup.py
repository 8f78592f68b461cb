"""pip install for the Python module ptpb (docs/python.md). The extension is built by
CMake (python/CMakeLists.txt, the same build as `make python`) for the interpreter that
runs this file, then copied into the wheel. Offline, with Debian's setuptools:

    /usr/bin/python3 -m pip install --no-build-isolation .
"""
import os
import shutil
import subprocess
import sys
import sysconfig

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = os.path.join(os.path.abspath(self.build_temp), "cmake")
        subprocess.check_call(["cmake", "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                               "-DPTPB_PYTHON=" + sys.executable])
        subprocess.check_call(["cmake", "--build", build, "-j", os.environ.get("JOBS", "2"),
                               "--target", "ptpb_python"])
        name = "ptpb" + sysconfig.get_config_var("EXT_SUFFIX")
        built = os.path.join(build, "python", name)
        if not os.path.exists(built):
            sys.exit(f"ptpb: CMake did not build {built} (see its messages: python3-dev and python3-numpy?)")
        dest = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        shutil.copyfile(built, dest)


setup(
    name="ptpb",
    version="0.1.0",
    description="Transient (time-resolved) photon-beam renderer: render scenes, get NumPy arrays",
    ext_modules=[Extension("ptpb", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    install_requires=["numpy"],
    python_requires=">=3.9",
)
