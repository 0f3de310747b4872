from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'iapf_common'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        # Each package installs its own files of the checkout's config/ tree (iapf_common.paths); here the robot
        # descriptions (iapf_common.robot).
        (f'share/{PACKAGE}/config/robots', glob('../../config/robots/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='IAPF maintainers',
    maintainer_email='iapf@example.org',
    description='Shared plumbing of the IAPF stack.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'iapf_env = iapf_common.dds:main',
    ]},
)
