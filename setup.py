"""catkin_python_setup entry: the pure-Python package lives in src/."""
from setuptools import setup

setup(
    name="manipulation_framework",
    version="0.1.0",
    packages=[
        "manipulation_framework",
        "manipulation_framework.model",
        "manipulation_framework.robot",
        "manipulation_framework.ros",
    ],
    package_dir={"": "src"},
)
