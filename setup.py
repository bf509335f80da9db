"""Build hook: ship the top-level suites/, distractors/ and demos/ inside the wheel.

People edit those folders at the repository root; a wheel (or `pip install .`) gets a
copy under rrl_bench/_data/, which rrl_bench.util.resources finds when there is no checkout.
"""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

SHIPPED = ("suites", "distractors", "demos")


class BuildPyWithData(build_py):
    def run(self):
        super().run()
        root = Path(__file__).resolve().parent
        for name in SHIPPED:
            if (root / name).is_dir():
                shutil.copytree(root / name, Path(self.build_lib) / "rrl_bench" / "_data" / name, dirs_exist_ok=True,
                                ignore=shutil.ignore_patterns("*.lock", "__pycache__"))


setup(cmdclass={"build_py": BuildPyWithData})
