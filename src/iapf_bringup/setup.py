from setuptools import find_packages, setup

PACKAGE = 'iapf_bringup'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='IAPF maintainers',
    maintainer_email='iapf@example.org',
    description='Launcher, demo, evaluation, MCAP recorder/player and Rerun traces of the IAPF stack.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'launch_graph = iapf_bringup.launch_graph:main',
        'demo = iapf_bringup.demo:main',
        'evaluate = iapf_bringup.evaluate:main',
        'benchmark_suite = iapf_bringup.suite:main',
        'bag_recorder = iapf_bringup.recorder_node:main',
        'bag_play = iapf_bringup.player:main',
        'rerun_bridge = iapf_bringup.rerun_bridge:main',
        'bag_to_rrd = iapf_bringup.bag_to_rrd:main',
        'bag_recover = iapf_bringup.bag_reader:main',
        'bag_replan = iapf_bringup.bag_replan:main',
    ]},
)
