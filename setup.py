from glob import glob
import os
import subprocess
import sys

from setuptools import find_packages, setup
from setuptools.command.install import install

package_name = 'auv_attitude'


class InstallCompiled(install):
    """
    Install, then compile the package's numba code into the installed tree's cache.

    ``colcon build`` (and pip) run this: the nodes then load machine code at start instead of
    compiling it for tens of seconds.  Without numba at build time (or on any failure) a
    warning says so and the nodes compile at their first start, before they subscribe.
    """

    def run(self):
        super().run()
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [self.install_lib] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep)
                                  if p]))
        try:
            done = subprocess.run([sys.executable, '-m', 'auv_attitude.core'],
                                  cwd=self.install_lib, env=env, capture_output=True,
                                  text=True, timeout=900)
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


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='auv_attitude maintainers',
    maintainer_email='maintainers@auv-attitude.dev',
    description='Launch-phase attitude estimation for an underwater vehicle with a MEMS IMU.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    cmdclass={'install': InstallCompiled},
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
