import os
from glob import glob

from setuptools import find_packages, setup

package_name = "tde_msgs_bridge"


def data_files():
    files = [
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ]
    # Picked up when the directories exist (paths are relative to this file's directory,
    # which is where pip and colcon run setup.py).
    for subdir, pattern in (("config", "*.yaml"), ("launch", "*.py")):
        matches = sorted(glob(os.path.join(subdir, pattern)))
        if matches:
            files.append((os.path.join("share", package_name, subdir), matches))
    return files


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=data_files(),
    package_data={package_name: ["fastdds_profile.xml", "fastdds_loopback.xml"]},  # found beside ros_env.py
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TDE maintainers",
    maintainer_email="maintainers@example.com",
    description="The topic contract, message conversions, input pairing, the node runner and the bag recorder.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = tde_msgs_bridge.recorder:main",
            "markers = tde_msgs_bridge.markers:main",
        ],
    },
)
