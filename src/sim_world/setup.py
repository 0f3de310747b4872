from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'sim_world'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        # This package's files of the checkout's config/ tree (iapf_common.paths).
        (f'share/{PACKAGE}/config', ['../../config/sim_world.yaml']),
        (f'share/{PACKAGE}/config/scenarios', glob('../../config/scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='IAPF maintainers',
    maintainer_email='iapf@example.org',
    description='Headless 2D world, scenarios, episode runner and metrics of the IAPF stack.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'sim_world = sim_world.sim_world_node:main',
    ]},
)
