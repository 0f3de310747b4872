from setuptools import find_packages, setup

PACKAGE = 'iapf_bringup'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        # This package's files of the checkout's config/ tree (iapf_common.paths).
        (f'share/{PACKAGE}/config', ['../../config/bag_recorder.yaml', '../../config/rerun_bridge.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='IAPF maintainers',
    maintainer_email='iapf@example.org',
    description='Launcher, demo, evaluation, MCAP recorder/player and Rerun traces of the IAPF stack.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'launch_graph = iapf_bringup.launch.launch_graph:main',
        'demo = iapf_bringup.demo:main',
        'evaluate = iapf_bringup.evaluation.evaluate:main',
        'benchmark_suite = iapf_bringup.evaluation.suite:main',
        'tune = iapf_bringup.evaluation.tune:main',
        'bag_recorder = iapf_bringup.bags.recorder_node:main',
        'bag_play = iapf_bringup.bags.player:main',
        'rerun_bridge = iapf_bringup.bags.rerun_bridge:main',
        'bag_to_rrd = iapf_bringup.bags.bag_to_rrd:main',
        'bag_recover = iapf_bringup.bags.bag_reader:main',
        'bag_replan = iapf_bringup.bags.bag_replan:main',
    ]},
)
