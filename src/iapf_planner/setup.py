from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'iapf_planner'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        # This package's files of the checkout's config/ tree (iapf_common.paths).
        (f'share/{PACKAGE}/config', ['../../config/iapf_planner.yaml']),
        (f'share/{PACKAGE}/config/profiles', glob('../../config/profiles/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='IAPF maintainers',
    maintainer_email='iapf@example.org',
    description='Classic APF and improved APF (IAPF) local planner.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'iapf_planner = iapf_planner.planner_node:main',
    ]},
)
