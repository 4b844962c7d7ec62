from setuptools import setup

package_name = "auv_guidance"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="AUV minimax MPC maintainers",
    maintainer_email="maintainers@example.org",
    description="3-D line-of-sight guidance and waypoint missions for the coupled AUV.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": ["guidance_node = auv_guidance.guidance_node:main"]},
)
