# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""ament_python build of frames_kin (colcon, or pip for the offline core and tools)."""
from glob import glob

from setuptools import Extension, find_packages, setup

PACKAGE = 'frames_kin'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'benchmarks']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('share/' + PACKAGE + '/launch', glob('launch/*.launch.py')),
    ],
    # Optional compiled kernels (frames_kin/core/_kernels.c, the module table, and one file per
    # kernel) and service conversions (frames_kin/ros/_srvconv.c): without a C compiler the build
    # goes on and the package runs its pure-Python paths (see docs/kernels.md).
    ext_modules=[Extension('frames_kin.core._kernels',
                           ['frames_kin/core/_kernels.c', 'frames_kin/core/_rotations.c',
                            'frames_kin/core/_integrator.c', 'frames_kin/core/_frames.c',
                            'frames_kin/core/_filter.c'],
                           depends=sorted(glob('frames_kin/core/*.h')),
                           extra_compile_args=['-O3', '-ffp-contract=off', '-fno-math-errno', '-pthread'],
                           extra_link_args=['-pthread'], optional=True),
                 # the transform_vector service's request and response as tuples (frames_kin/ros/srvconv.py)
                 Extension('frames_kin.ros._srvconv', ['frames_kin/ros/_srvconv.c'],
                           extra_compile_args=['-O2'], optional=True)],
    install_requires=['setuptools', 'numpy', 'pyyaml', 'rosbags'],
    zip_safe=False,
    maintainer='frames_kin developers',
    maintainer_email='frames-kin@example.org',
    description='Attitude integration and frame transforms for ROS 2.',
    license='Apache-2.0',
    extras_require={'test': ['pytest', 'hypothesis', 'scipy']},
    entry_points={
        'console_scripts': [
            'attitude_node = frames_kin.ros.node:main',
            'attitude_lifecycle_node = frames_kin.ros.lifecycle_node:main',
            'frames-kin-replay = frames_kin.tools.replay:main',
            'frames-kin-simulate = frames_kin.tools.simulate:main',
            'frames-kin-play = frames_kin.tools.play:main',
            'frames-kin-regress = frames_kin.tools.regress:main',
            'frames-kin-demo = frames_kin.tools.demo:main',
            'frames-kin-calibrate-mag = frames_kin.tools.calibrate_mag:main',
        ],
    },
)
