"""ament_python packaging for crazyflie_sil.

The same file serves colcon (``colcon build`` → ``install/crazyflie_sil/lib/crazyflie_sil/<exe>``,
what ``ros2 run`` executes) and plain pip (the executables land on PATH).
``pip install -e .`` skips ``data_files``; the code therefore also finds ``config/`` in the
source tree (see ``crazyflie_sil/paths.py``).
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "crazyflie_sil"
NODES = ("plant", "sensors", "controller", "commander", "recorder")

ROS_WHEELS = [
    "ros-rclpy",
    "ros-rmw-fastrtps-cpp",
    "ros-geometry-msgs",
    "ros-sensor-msgs",
    "ros-nav-msgs",
    "ros-std-msgs",
    "ros-rosgraph-msgs",
    "ros-ament-index-python",
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "bench"]),
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config/profiles", glob("config/profiles/*.yaml")),
        (f"share/{PACKAGE}/config/plans", glob("config/plans/*.yaml")),
        (f"share/{PACKAGE}/config/dds", glob("config/dds/*.xml")),
        (f"share/{PACKAGE}/msg_defs", glob("msg_defs/*.msg")),
    ],
    python_requires=">=3.10",
    install_requires=[
        "numpy>=1.24",
        "numba>=0.60",
        "PyYAML>=6",
        "rosbags>=0.10",
        "matplotlib>=3.7",
        "scipy>=1.10",
        *ROS_WHEELS,
    ],
    # mcap and mcap-ros2-support: the tests' independent MCAP reader (the package reads its
    # bags with its own reader in crazyflie_sil/bag/reader.py)
    extras_require={"test": ["pytest>=7", "ruff>=0.4", "mcap>=1.1", "mcap-ros2-support>=0.5",
                             "colcon-common-extensions", "colcon-ros"]},
    zip_safe=True,
    maintainer="crazyflie_sil maintainers",
    maintainer_email="maintainers@example.com",
    description="Software-in-the-loop simulator of the Crazyflie 2.1 cascaded PID firmware for ROS 2",
    license="MIT",
    entry_points={
        "console_scripts": [
            "crazyflie-sil = crazyflie_sil.cli:main",
            *(f"{name} = crazyflie_sil.nodes.{name}:main" for name in NODES),
        ],
    },
)
