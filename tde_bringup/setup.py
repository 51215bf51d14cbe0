from setuptools import find_packages, setup

setup(
    name="tde_bringup",
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/tde_bringup"]),
        ("share/tde_bringup", ["package.xml"]),
        ("share/tde_bringup/launch", ["launch/tde_graph.launch.py"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TDE maintainers",
    maintainer_email="maintainers@example.com",
    description="Bring-up of the TDE graph: the launch file, tde-graph, the component container and the demo.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "container = tde_bringup.container:main",
            "tde-graph = tde_bringup.graph:main",
            "tde-demo = tde_bringup.demo:main",
            "tde-lifecycle = tde_bringup.lifecycle:main",
        ],
    },
)
