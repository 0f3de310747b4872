from setuptools import find_packages, setup

PACKAGE = 'hybrid_leg_kinematics'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml', 'README.md']),
        # This package's files of the checkout's config/ tree (iapf_common.paths).
        (f'share/{PACKAGE}/config', ['../../config/hybrid_leg_kinematics.yaml', '../../config/robot_geometry.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='IAPF maintainers',
    maintainer_email='iapf@example.org',
    description='Kinematics of the wheel-foot hybrid 6-UPUR + 3P parallel-leg robot: geometry, Pinocchio '
                'closed-loop IK, tricycle wheel drive, stepping gait.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'hybrid_leg_kinematics = hybrid_leg_kinematics.kinematics_node:main',
    ]},
)
