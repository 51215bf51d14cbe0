import os
from glob import glob

from setuptools import find_packages, setup

package_name = "tde_description"
URDF_DIR = os.path.join(package_name, "urdf")  # package data, and share/<package>/urdf (ROS convention)

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={package_name: ["urdf/*.urdf"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/urdf", sorted(glob(os.path.join(URDF_DIR, "*.urdf")))),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="TDE maintainers",
    maintainer_email="maintainers@example.com",
    description="Robot descriptions (mesh-free URDF) of the planar arms, the UR5e and the Panda.",
    license="Apache-2.0",
)
