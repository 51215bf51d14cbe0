from setuptools import find_packages, setup

package_name = "tde_viz"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        # Foxglove and PlotJuggler layouts, opened on any bag of the graph (docs/visualization.md)
        ("share/" + package_name + "/layouts", ["layouts/tde.foxglove.json", "layouts/tde.plotjuggler.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TDE maintainers",
    maintainer_email="maintainers@example.com",
    description="The live view: a Foxglove WebSocket server forwarding the graph, and the layouts.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "tde-live = tde_viz.live:main",
        ],
    },
)
