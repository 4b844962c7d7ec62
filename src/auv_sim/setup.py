from glob import glob

from setuptools import setup

package_name = "auv_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        # The project's parameter files live at the repository root (config/), shared by
        # every package; a colcon install copies them into this package's share.
        ("share/" + package_name + "/config", glob("../../config/*.yaml")),
        ("share/" + package_name + "/config/missions", glob("../../config/missions/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="AUV minimax MPC maintainers",
    maintainer_email="maintainers@example.org",
    description="Naminow-D 6-DoF plant with ocean-wave disturbance, the plain closed loop and the auv-sil command.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [
        "auv-sil = auv_sim.cli:main",
        "plant_node = auv_sim.plant_node:main",
    ]},
)
