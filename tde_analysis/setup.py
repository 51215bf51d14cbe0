from setuptools import find_packages, setup

setup(
    name="tde_analysis",
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/tde_analysis"]),
        ("share/tde_analysis", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TDE maintainers",
    maintainer_email="maintainers@example.com",
    description="Offline analysis of recorded runs: bag reading, scoring, reports, replay, bag repair.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "tde-score = tde_analysis.score:main",
            "tde-replay = tde_analysis.replay:main",
            "tde-bag-repair = tde_analysis.bag_repair:main",
            "tde-animate = tde_analysis.animate:main",
        ],
    },
)
