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
        # The stack's single config tree (parameter files, scenarios, robot geometry) ships with this package.
        (f'share/{PACKAGE}/config', glob('../../config/*.yaml')),
        (f'share/{PACKAGE}/config/scenarios', glob('../../config/scenarios/*.yaml')),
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
