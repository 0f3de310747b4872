"""Rerun mapping: geometry helpers, the .rrd written (offline converter) loaded back and checked."""
import dataclasses
import math
from types import SimpleNamespace as NS

import numpy as np
import pytest
import rerun as rr
from mcap_ros2._dynamic import serialize_dynamic
from rerun.chunk import RrdReader

from hybrid_leg_kinematics.configuration import load_robot_geometry
from iapf_common.parameters import validate
from iapf_bringup.bags import mcap_layout as layout
from iapf_bringup.bags.bag_to_rrd import convert, run
from iapf_bringup.bags.bag_reader import BagReadError
from iapf_bringup.bags.recorder import BagWriter
from iapf_bringup.bags.rerun_mapping import (GUIDANCE_CODES, MAPPING_PARAMETERS, TIMELINE, TOPIC_TYPES, RerunMapper,
                                        arrow_of, blueprint, grid_image, marker_geometry, planner_parameters)

PARAMS = validate(MAPPING_PARAMETERS, {"heatmap_period_s": 0.5, "heatmap_half_extent_m": 2.0})
PLANNER = planner_parameters()


def test_the_trace_draws_with_the_planners_run_parameters():
    assert PLANNER.robot_radius_m == 0.5 and PLANNER.k_rx == 1000.0 and PLANNER.rho0_m == 2.0


def marker(**fields):
    base = dict(action=0, ns="", id=0, type=0, points=[], scale=NS(x=1.0, y=1.0, z=1.0),
                pose=NS(position=NS(x=0.0, y=0.0, z=0.0), orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0)))
    base.update(fields)
    return NS(**base)


def test_marker_geometry_and_arrows():
    cube = marker(type=1, scale=NS(x=2.0, y=1.0, z=1.0),
                  pose=NS(position=NS(x=1.0, y=1.0, z=0.0),
                          orientation=NS(x=0.0, y=0.0, z=math.sin(math.pi / 4), w=math.cos(math.pi / 4))))
    cylinder = marker(type=3, scale=NS(x=0.6, y=0.6, z=1.0), pose=NS(position=NS(x=4.0, y=0.0, z=0.0),
                                                                    orientation=NS(x=0, y=0, z=0, w=1)))
    wall = marker(type=4, points=[NS(x=0.0, y=0.0, z=0.0), NS(x=5.0, y=0.0, z=0.0)])
    deleted = marker(type=2, action=2)
    strips, centers, radii = marker_geometry([cube, cylinder, wall, deleted])
    np.testing.assert_allclose(strips[0][:4], [[1.5, 0.0], [1.5, 2.0], [0.5, 2.0], [0.5, 0.0]], atol=1e-12)
    assert centers == [[4.0, 0.0]] and radii == [0.3]
    by_points = marker(points=[NS(x=1.0, y=1.0, z=0.0), NS(x=2.0, y=3.0, z=0.0)])
    assert arrow_of(by_points) == ([1.0, 1.0], [1.0, 2.0])
    origin, vector = arrow_of(cube)
    assert origin == [1.0, 1.0] and vector == pytest.approx([0.0, 2.0], abs=1e-12)


def encoded(type_name, value):
    return serialize_dynamic(type_name, layout.full_message_definition(type_name))[type_name](value)


def pose(x, y, yaw=0.0):
    return {"position": {"x": x, "y": y, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}}


def arrow(i, dx):
    return {"ns": "forces", "id": i, "type": 0, "action": 0, "pose": pose(0.0, 0.0), "scale": {"x": 0.05},
            "points": [{"x": 0.0, "y": 0.0, "z": 0.0}, {"x": dx, "y": 0.5, "z": 0.0}]}


STEPS = 10
SCAN = {"angle_min": -0.5, "angle_increment": 0.1, "range_min": 0.1, "range_max": 5.0,
        "ranges": [1.0 + 0.1 * k for k in range(19)] + [9.0]}  # the last beam is beyond range_max: no point


def robot_pose(i):
    """The demo's ground truth at step i: driving along x while turning left."""
    return 0.1 * i, 0.02 * i, 0.15 * i


def moving_obstacles(i):
    """The demo's /sim/obstacles at step i: (x, y, radius) of two moving obstacles (plus a deleted marker)."""
    return [(2.0 + 0.1 * i, -1.0, 0.3), (3.0, 1.0 - 0.2 * i, 0.4)]


def expected_scan_points(x, y, yaw, mount=(0.0, 0.0, 0.0)):
    """World coordinates of the SCAN returns taken from a robot at (x, y, yaw) with the laser at ``mount``."""
    laser_x = x + math.cos(yaw) * mount[0] - math.sin(yaw) * mount[1]
    laser_y = y + math.sin(yaw) * mount[0] + math.cos(yaw) * mount[1]
    bearings = [yaw + mount[2] + SCAN["angle_min"] + SCAN["angle_increment"] * k for k in range(19)]
    return [[laser_x + r * math.cos(b), laser_y + r * math.sin(b)] for r, b in zip(SCAN["ranges"], bearings)]


def write_demo_bag(bag_dir):
    writer = BagWriter(bag_dir)
    wall = {"type": 4, "action": 0, "pose": pose(0.0, 0.0), "points": [{"x": -1.0, "y": 2.0}, {"x": 5.0, "y": 2.0}]}
    writer.write("/sim/world_markers", TOPIC_TYPES["/sim/world_markers"], encoded(
        TOPIC_TYPES["/sim/world_markers"], {"markers": [wall]}), 0)
    writer.write("/goal_pose", TOPIC_TYPES["/goal_pose"], encoded(TOPIC_TYPES["/goal_pose"], {"pose": pose(4.0, 0.0)}), 0)
    for i in range(STEPS):
        t = 100_000_000 * (i + 1)
        writer.write("/sim/ground_truth", TOPIC_TYPES["/sim/ground_truth"], encoded(
            TOPIC_TYPES["/sim/ground_truth"], {"pose": {"pose": pose(*robot_pose(i))}}), t)
        writer.write("/scan", TOPIC_TYPES["/scan"], encoded(TOPIC_TYPES["/scan"], SCAN), t + 1)
        obstacles = [{"type": 3 - k, "action": 0, "id": k, "pose": pose(ox, oy), "scale": {"x": 2 * r, "y": 2 * r}}
                     for k, (ox, oy, r) in enumerate(moving_obstacles(i))]
        deleted = {"type": 3, "action": 2, "id": 9, "pose": pose(-7.0, -7.0), "scale": {"x": 1.0}}
        writer.write("/sim/obstacles", TOPIC_TYPES["/sim/obstacles"], encoded(
            TOPIC_TYPES["/sim/obstacles"], {"markers": obstacles + [deleted]}), t + 1)
        writer.write("/cmd_vel", TOPIC_TYPES["/cmd_vel"], encoded(
            TOPIC_TYPES["/cmd_vel"], {"linear": {"x": 0.05 * i}, "angular": {"z": 0.1}}), t + 2)
        writer.write("/iapf/markers", TOPIC_TYPES["/iapf/markers"], encoded(
            TOPIC_TYPES["/iapf/markers"], {"markers": [arrow(0, 1.0), arrow(1, -0.5), arrow(2, 0.5)]}), t + 3)
        writer.write("/iapf/status", TOPIC_TYPES["/iapf/status"], encoded(TOPIC_TYPES["/iapf/status"], {
            "status": [{"name": "iapf", "values": [{"key": "mode", "value": "goal" if i < 5 else "virtual_trap"},
                                                   {"key": "guidance", "value": "direct" if i < 3 else "path"}]}]}),
            t + 4)
        writer.write("/iapf/virtual_goal", TOPIC_TYPES["/iapf/virtual_goal"], encoded(
            TOPIC_TYPES["/iapf/virtual_goal"], {"point": {"x": 1.0, "y": 1.0}}), t + 5)
        writer.write("/joint_commands", TOPIC_TYPES["/joint_commands"], encoded(TOPIC_TYPES["/joint_commands"], {
            "name": ["left_drive_wheel", "right_drive_wheel", "foot_main_cylinder_1", "guide_wheel_steering"],
            "position": [0.0, 0.0, 0.2 + 0.01 * i, 1.0],
            "velocity": [1.0 * i, 2.0 * i, 0.0, 0.0]}), t + 6)
    for t, path in ((300_000_000, GLOBAL_PATH), (700_000_000, [])):
        writer.write("/iapf/global_path", TOPIC_TYPES["/iapf/global_path"], encoded(
            TOPIC_TYPES["/iapf/global_path"], {"header": {"frame_id": "map"},
                                               "poses": [{"pose": pose(x, y)} for x, y in path]}), t + 7)
    writer.write("/iapf/grid", TOPIC_TYPES["/iapf/grid"], encoded(TOPIC_TYPES["/iapf/grid"], {
        "header": {"frame_id": "map"}, "info": {"resolution": 0.5, "width": 3, "height": 2, "origin": pose(-1.0, 2.0)},
        "data": GRID_DATA}), 500_000_000)
    writer.close()


GLOBAL_PATH = [(0.0, 0.0), (1.0, 2.5), (4.0, 0.0)]
GRID_DATA = [-1, 0, 100, 50, 0, -1]
"""A 3 x 2 grid, rows from the origin: (ix, iy) = (0, 0) unknown, (1, 0) free, (2, 0) occupied, ..."""


def rows_by_entity(rrd_path):
    rows, timelines = {}, {}
    for chunk in RrdReader(rrd_path).stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
        timelines.setdefault(chunk.entity_path, set()).update(chunk.timeline_names)
    return rows, timelines


def test_bag_to_rrd_writes_every_entity_on_the_sim_time_timeline(tmp_path):
    write_demo_bag(tmp_path / "demo")
    report = convert(tmp_path / "demo", tmp_path / "demo.rrd", PARAMS)
    assert report.logged == 2 + 8 * STEPS + 3 and not report.truncated
    rows, timelines = rows_by_entity(tmp_path / "demo.rrd")
    per_step = ["/world/robot", "/world/robot/heading", "/world/scan", "/world/moving_obstacles",
                "/world/forces/attractive",
                "/world/forces/repulsive", "/world/forces/total", "/world/virtual_target", "/plots/v", "/plots/omega",
                "/plots/mode", "/plots/guidance", "/plots/wheel_speeds/left_drive_wheel",
                "/plots/wheel_speeds/right_drive_wheel",
                "/plots/cylinders/foot_main_cylinder_1"]
    for entity in per_step:
        assert rows.get(entity) == STEPS, entity
        assert TIMELINE in timelines[entity]
    assert rows["/world/obstacles/walls"] == 1 and TIMELINE not in timelines["/world/obstacles/walls"]
    assert rows["/world/goal"] == 1
    assert rows["/plots/mode_changes"] == 2
    assert rows["/world/path"] == 2  # every path_period_s = 0.5 s of the 1 s run
    assert rows["/world/potential"] >= 2  # heatmap_period_s = 0.5 s
    assert not any("steering" in entity for entity in rows)  # an angle is neither a wheel speed nor a length
    assert rows["/world/global_path"] == 2  # the path, then its clearing (an empty path)
    assert rows["/world/grid"] >= 2  # Transform3D + Image
    reader = RrdReader(tmp_path / "demo.rrd")
    assert len(reader.blueprints()) == 1


def column(rrd_path, entity, name):
    values = []
    for chunk in RrdReader(rrd_path).stream():
        if chunk.entity_path == entity:
            batch = chunk.to_record_batch()
            if name in batch.schema.names:
                values += batch.column(batch.schema.get_field_index(name)).to_pylist()
    return values


def test_global_path_grid_and_guidance_mode_carry_the_message_values(tmp_path):
    write_demo_bag(tmp_path / "demo")
    convert(tmp_path / "demo", tmp_path / "demo.rrd", PARAMS)
    strips = column(tmp_path / "demo.rrd", "/world/global_path", "LineStrips2D:strips")
    assert len(strips) == 2
    np.testing.assert_allclose(np.array(strips[0][0]), GLOBAL_PATH)
    assert strips[1] == []
    translation = column(tmp_path / "demo.rrd", "/world/grid", "Transform3D:translation")
    scale = column(tmp_path / "demo.rrd", "/world/grid", "Transform3D:scale")
    assert translation == [[pytest.approx([-1.0, 2.0, 0.0])]] and scale == [[pytest.approx([0.5, 0.5, 1.0])]]
    grid_order = column(tmp_path / "demo.rrd", "/world/grid", "Image:draw_order")
    heat_order = column(tmp_path / "demo.rrd", "/world/potential", "Image:draw_order")
    assert grid_order[0][0] < heat_order[0][0]  # the grid is drawn under the heat map
    guidance = [v[0] for v in column(tmp_path / "demo.rrd", "/plots/guidance", "Scalars:scalars")]
    assert guidance == [GUIDANCE_CODES["direct"]] * 3 + [GUIDANCE_CODES["path"]] * (STEPS - 3)


def test_grid_image_maps_unknown_free_and_occupied_cells():
    image = grid_image(np.array(GRID_DATA, dtype=np.int8), 3, 2)
    assert image.shape == (2, 3, 4) and image.dtype == np.uint8
    assert image[0, 0, 3] == 0 and image[1, 2, 3] == 0  # unknown: transparent
    assert tuple(image[0, 1]) == (255, 255, 255, 160)  # free: light
    assert tuple(image[0, 2, :3]) == (0, 0, 0)  # occupied: black
    assert 126 <= image[1, 0, 0] <= 128  # 50 %: mid grey


def test_blueprint_has_the_guidance_plot_and_the_world_view_holds_grid_and_path():
    world_view, plots = blueprint().root_container.contents
    assert world_view.origin == "world"  # world/grid and world/global_path are drawn in it
    assert "plots/guidance" in [view.origin for view in plots.contents]


def test_sim_time_values_and_scalars_are_the_logged_ones(tmp_path):
    write_demo_bag(tmp_path / "demo")
    convert(tmp_path / "demo", tmp_path / "demo.rrd", PARAMS)
    times_ns, values = logged_scalars(tmp_path / "demo.rrd", "/plots/v")
    assert times_ns == [100_000_000 * (i + 1) + 2 for i in range(STEPS)]
    assert values == pytest.approx([0.05 * i for i in range(STEPS)])


def logged_scalars(rrd_path, entity):
    """Sim times (ns) and values of an entity's scalars, in time order. The SDK batches a stream into chunks by
    time and size, so a busy machine may split one entity's rows over several chunks."""
    rows = []
    for chunk in RrdReader(rrd_path).stream():
        if chunk.entity_path == entity:
            batch = chunk.to_record_batch()
            rows += zip(batch.column(batch.schema.get_field_index(TIMELINE)).cast("int64").to_pylist(),
                        [v[0] for v in batch.column(batch.schema.get_field_index("Scalars:scalars")).to_pylist()])
    rows.sort()
    return [t for t, _ in rows], [v for _, v in rows]


def times_ns(rrd_path, entity):
    times = []
    for chunk in RrdReader(rrd_path).stream():
        if chunk.entity_path == entity and TIMELINE in chunk.timeline_names:
            batch = chunk.to_record_batch()
            times += batch.column(batch.schema.get_field_index(TIMELINE)).cast("int64").to_pylist()
    return times


def test_moving_obstacles_carry_positions_and_radii_at_each_step(tmp_path):
    write_demo_bag(tmp_path / "demo")
    convert(tmp_path / "demo", tmp_path / "demo.rrd", PARAMS)
    positions = column(tmp_path / "demo.rrd", "/world/moving_obstacles", "Points2D:positions")
    radii = column(tmp_path / "demo.rrd", "/world/moving_obstacles", "Points2D:radii")
    assert len(positions) == len(radii) == STEPS
    for i in range(STEPS):
        np.testing.assert_allclose(positions[i], [[x, y] for x, y, _ in moving_obstacles(i)], atol=1e-12)
        assert radii[i] == pytest.approx([r for _, _, r in moving_obstacles(i)])
    assert times_ns(tmp_path / "demo.rrd", "/world/moving_obstacles") == \
        [100_000_000 * (i + 1) + 1 for i in range(STEPS)]


def test_scan_points_are_in_the_world_frame_of_the_robot_pose(tmp_path):
    write_demo_bag(tmp_path / "demo")
    convert(tmp_path / "demo", tmp_path / "demo.rrd", PARAMS)
    scans = column(tmp_path / "demo.rrd", "/world/scan", "Points2D:positions")
    assert len(scans) == STEPS
    for i in range(STEPS):
        np.testing.assert_allclose(scans[i], expected_scan_points(*robot_pose(i)), atol=1e-5)  # float32 storage
    robots = column(tmp_path / "demo.rrd", "/world/robot", "Points2D:positions")
    np.testing.assert_allclose([r[0] for r in robots], [robot_pose(i)[:2] for i in range(STEPS)], atol=1e-6)


def test_scan_points_use_the_laser_mount_of_the_planner_parameters(tmp_path):
    mount = (0.3, -0.1, 0.25)
    planner = dataclasses.replace(PLANNER, laser_x_m=mount[0], laser_y_m=mount[1], laser_yaw_rad=mount[2])
    recording = rr.RecordingStream("test")
    recording.save(str(tmp_path / "mount.rrd"))
    mapper = RerunMapper(recording, PARAMS, planner)
    odometry = NS(pose=NS(pose=NS(position=NS(x=1.5, y=-2.0, z=0.0),
                                  orientation=NS(x=0.0, y=0.0, z=math.sin(1.2 / 2), w=math.cos(1.2 / 2)))))
    assert mapper.handle("/odom", odometry, 1_000_000_000)
    assert mapper.handle("/scan", NS(**SCAN), 1_000_000_001)
    recording.flush()
    recording.disconnect()
    (points,) = column(tmp_path / "mount.rrd", "/world/scan", "Points2D:positions")
    np.testing.assert_allclose(points, expected_scan_points(1.5, -2.0, 1.2, mount), atol=1e-5)
    assert times_ns(tmp_path / "mount.rrd", "/world/scan") == [1_000_000_001]


def test_mapper_logs_to_an_in_memory_stream_and_ignores_unmapped_topics():
    recording = rr.RecordingStream("test")
    memory = recording.memory_recording()
    mapper = RerunMapper(recording, PARAMS, PLANNER)
    assert not mapper.handle("/unknown", None, 0)
    assert mapper.handle("/cmd_vel", NS(linear=NS(x=0.2), angular=NS(z=0.1)), 5)
    assert mapper.handle("/scan", NS(ranges=[1.0], angle_min=0.0, angle_increment=0.1, range_min=0.1,
                                     range_max=5.0), 6)
    assert mapper.scan_xy.shape == (0, 2)
    recording.flush()
    assert len(memory.drain_as_bytes()) > 0


def test_converter_errors_are_one_line(tmp_path, capsys):
    assert run([str(tmp_path / "nope")]) == 1
    assert capsys.readouterr().err.strip().startswith("bag_to_rrd: error: no such bag")
    with pytest.raises(BagReadError):
        convert(tmp_path / "nope", tmp_path / "x.rrd", PARAMS)


def test_cylinder_plots_are_lengths_the_joint_extension_plus_the_minimum_length(tmp_path):
    write_demo_bag(tmp_path / "demo")
    convert(tmp_path / "demo", tmp_path / "demo.rrd", PARAMS)
    _, values = logged_scalars(tmp_path / "demo.rrd", "/plots/cylinders/foot_main_cylinder_1")
    minimum_m = load_robot_geometry().legs["foot"].main_min_length_m
    assert values == pytest.approx([minimum_m + 0.2 + 0.01 * i for i in range(STEPS)])  # the bag's extensions
