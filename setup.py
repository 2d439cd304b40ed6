"""herd-robosuite: continuous human-hand-to-robot evolution as a robosuite plugin.

The source tree keeps robosuite model classes in ``models/`` and environments in
``tasks/``; they install as ``herd_robosuite.models`` and ``herd_robosuite.tasks``.
"""
from setuptools import find_packages, setup

# Source folder -> installed package. Sub-packages of each are found automatically.
ROOTS = {"herd_robosuite": "herd_robosuite", "herd_robosuite.models": "models", "herd_robosuite.tasks": "tasks"}


def _packages():
    found = []
    for package, folder in ROOTS.items():
        found.append(package)
        found += [f"{package}.{sub}" for sub in find_packages(folder)]
    return found


setup(
    name="herd-robosuite",
    version="0.1.0",
    description="Learn manipulation from a human demonstration by evolving a human hand into a robot (robosuite plugin)",
    long_description=open("README.md", encoding="utf-8").read(),
    long_description_content_type="text/markdown",
    python_requires=">=3.10",
    packages=_packages(),
    package_dir=ROOTS,
    # Data files shipped beside the code (parameter spaces, controller configs,
    # scenes, demonstrations, trained policies).
    package_data={"": ["*.yaml", "*.json", "*.xml", "*.npz", "*.csv", "*.safetensors", "*.png", "data/*", "data/**/*",
                      "policies/*.safetensors"]},
    install_requires=[
        "robosuite>=1.5,<1.6",
        "mujoco>=3.3,<3.10",
        "numpy>=1.23",
        "scipy>=1.10",
        "torch>=2.1,<3",
        "trimesh>=4.0",
        "manifold3d>=2.3",
        "lxml>=4.9",
        "gymnasium>=1.0",
        "gymnasium-robotics>=1.3",
        "stable-baselines3>=2.3",
        "sb3-contrib>=2.3",
        "c3d>=0.5",
        "pyyaml>=6.0",
        "tqdm>=4.60",
        "tensorboard>=2.12",
        "safetensors>=0.4",
        "matplotlib>=3.7",
    ],
    extras_require={
        "test": ["pytest>=7", "ray>=2.9"],  # the Ray backend is tested, not skipped
        "ray": ["ray>=2.9"],
    },
    entry_points={"console_scripts": ["herd=herd_robosuite.cli:main"]},
)
