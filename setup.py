"""catkin_python_setup entry: the pure-Python package lives in src/."""

from setuptools import find_packages, setup

setup(
    name="manipulation_framework",
    version="0.1.0",
    packages=find_packages("src"),
    package_dir={"": "src"},
    package_data={"manipulation_framework": ["collision/*.c", "planning/*.c", "pipeline/*.c"]},  # compiled on first use
)
