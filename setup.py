# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Build and install of the auv_attitude package (colcon, pip): the compiled estimator too."""

from glob import glob
import os
import subprocess
import sys

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py
from setuptools.command.install import install
from setuptools.command.install_lib import install_lib

package_name = 'auv_attitude'


class InstallCompiled(install):
    """
    Install, then compile the package's code in the installed tree.

    ``colcon build`` (and pip) run this: the estimator's per-message path ahead of time (copied
    from the checkout when ``make venv`` built it from the same sources) and the simulation into
    numba's cache, so the nodes start without compiling.  Without numba or a C compiler at build
    time (or on any failure) a line says so and the nodes compile what they need at their first
    start, before they subscribe.
    """

    def run(self):
        super().run()
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [self.install_lib] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep)
                                  if p]))
        try:
            source = os.path.dirname(os.path.abspath(__file__))
            done = subprocess.run([sys.executable, '-m', 'auv_attitude.core', '--install', source],
                                  cwd=self.install_lib, env=env, capture_output=True,
                                  text=True, timeout=1800)
        except (OSError, subprocess.SubprocessError) as err:
            print(f'auv_attitude: compiled code not cached at install ({err}); the nodes will '
                  'compile it when they start')
            return
        if done.returncode != 0:
            print('auv_attitude: compiled code not cached at install '
                  f'({(done.stderr.strip().splitlines() or ["?"])[-1]}); the nodes will '
                  'compile it when they start')
        else:
            print(done.stdout.strip() + f' (cached in {self.install_lib})')


class QuietBuildPy(build_py):
    """build_py that skips byte-compiling silently when Python is told not to write bytecode."""

    def byte_compile(self, files):
        # PYTHONDONTWRITEBYTECODE (colcon's test step and many shells set it) asks for no .pyc;
        # setuptools would say "byte-compiling is disabled" on stderr and colcon report
        # "1 package had stderr output" for a build that did what it was asked.
        if not sys.dont_write_bytecode:
            super().byte_compile(files)


class QuietInstallLib(install_lib):
    """install_lib that skips byte-compiling silently when Python writes no bytecode."""

    def byte_compile(self, files):
        if not sys.dont_write_bytecode:
            super().byte_compile(files)


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/sensors', glob('config/sensors/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='auv_attitude maintainers',
    maintainer_email='maintainers@auv-attitude.dev',
    description='Launch-phase attitude estimation for an underwater vehicle with a MEMS IMU.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    cmdclass={'install': InstallCompiled, 'build_py': QuietBuildPy,
              'install_lib': QuietInstallLib},
    entry_points={
        'console_scripts': [
            'launch_sim = auv_attitude.nodes.launch_sim:main',
            'attitude_estimator = auv_attitude.nodes.attitude_estimator:main',
            'attitude_estimator_lifecycle = '
            'auv_attitude.nodes.attitude_estimator_lifecycle:main',
            'attitude_evaluator = auv_attitude.nodes.attitude_evaluator:main',
            'bag_recorder = auv_attitude.nodes.bag_recorder:main',
            'bag_player = auv_attitude.nodes.bag_player:main',
            'auv-attitude = auv_attitude.cli:main',
        ],
    },
)
