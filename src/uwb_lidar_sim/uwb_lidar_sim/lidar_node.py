"""``lidar_sim`` node: the simulated Delta-1A (paper Section 6.4) publishing ``/scan`` at ``rate_hz`` of sim time.

Driven by sim_world (:class:`~uwb_lidar_sim.sim_inputs.SensorDriver`): the world of ``/sim/scenario`` (or the
``scenario`` parameter, which must then be the sim's), one scan on the ground truth of each sim step at which
a sample is due (instants ``k / rate_hz`` from t = 0): world surfaces at the step (``world.geometry_at(t)``),
one :class:`~uwb_lidar_sim.lidar_model.LidarModel` scan from the true pose, stamped with the step's sim time,
frame ``laser``; every step is reported on ``/sim/sensor_ticks`` for sim_world's lockstep.
"""
from __future__ import annotations

from sensor_msgs.msg import LaserScan

from iapf_common.lifecycle import ManagedNode
from iapf_common.node_main import main_for
from iapf_common.parameters import build
from uwb_lidar_sim.lidar_model import LidarConfig, LidarModel
from uwb_lidar_sim.params import LIDAR_PARAMETERS, LIDAR_RULES
from uwb_lidar_sim.sim_inputs import SensorDriver

SCAN_TOPIC = "/scan"


class LidarSimNode(ManagedNode):
    """The simulated lidar, a managed node (:mod:`iapf_common.lifecycle`): configure validates the parameters
    and builds the model, publishers and the driver (the scenario); it scans while active."""

    def __init__(self, **node_kwargs):
        super().__init__("lidar_sim", **node_kwargs)
        self._model: LidarModel | None = None

    def configure(self) -> None:
        values = self.parameter_values(LIDAR_PARAMETERS, LIDAR_RULES)
        self._model = LidarModel(build(LidarConfig, values), seed=values["seed"])
        self._frame_id = values["frame_id"]
        self._publisher = self.create_publisher(LaserScan, SCAN_TOPIC, 10)
        self.driver = SensorDriver(self, values["scenario"], values["rate_hz"], self._sample, [self._publisher])

    def cleanup(self) -> None:
        self._model = self.driver = None

    def _sample(self, world, t_s: float, stamp, pose) -> list[str]:
        if pose is None:
            return []
        ranges = self._model.scan(world.geometry_at(t_s), pose)
        self._publisher.publish(self._scan_message(stamp, ranges))
        return [SCAN_TOPIC]

    def _scan_message(self, stamp, ranges) -> LaserScan:
        meta = self._model.metadata
        message = LaserScan()
        message.header.stamp = stamp
        message.header.frame_id = self._frame_id
        message.angle_min = meta.angle_min_rad
        message.angle_max = meta.angle_max_rad
        message.angle_increment = meta.angle_increment_rad
        message.time_increment = meta.time_increment_s
        message.scan_time = meta.scan_time_s
        message.range_min = meta.range_min_m
        message.range_max = meta.range_max_m
        message.ranges = ranges.astype(float).tolist()
        return message


main = main_for(LidarSimNode, "lidar_sim", LIDAR_PARAMETERS)

if __name__ == "__main__":
    main()
