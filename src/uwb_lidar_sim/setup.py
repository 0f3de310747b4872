from setuptools import find_packages, setup

PACKAGE = 'uwb_lidar_sim'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        # This package's files of the checkout's config/ tree (iapf_common.paths).
        (f'share/{PACKAGE}/config', ['../../config/lidar_sim.yaml', '../../config/uwb_sim.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='IAPF maintainers',
    maintainer_email='iapf@example.org',
    description='Simulated Delta-1A lidar and UWB ranging/multilateration for the IAPF stack.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'lidar_sim = uwb_lidar_sim.lidar_node:main',
        'uwb_sim = uwb_lidar_sim.uwb_node:main',
    ]},
)
