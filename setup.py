from glob import glob

from setuptools import find_packages, setup

package_name = 'auv_attitude'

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
    entry_points={
        'console_scripts': [
            'launch_sim = auv_attitude.nodes.launch_sim:main',
            'attitude_estimator = auv_attitude.nodes.attitude_estimator:main',
            'attitude_evaluator = auv_attitude.nodes.attitude_evaluator:main',
            'bag_recorder = auv_attitude.nodes.bag_recorder:main',
            'bag_player = auv_attitude.nodes.bag_player:main',
            'auv-attitude = auv_attitude.cli:main',
        ],
    },
)
