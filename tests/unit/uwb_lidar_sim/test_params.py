"""lidar_sim / uwb_sim parameter schemas: defaults validate, the config files validate, bad values are refused."""
import pytest

from iapf_common.parameters import ParameterError, build, load_ros_params_file, validate
from iapf_common.paths import config_file
from uwb_lidar_sim.lidar_model import LidarConfig
from uwb_lidar_sim.params import LIDAR_PARAMETERS, LIDAR_RULES, UWB_PARAMETERS, UWB_RULES, anchors_xy
from uwb_lidar_sim.uwb_ranging import UwbConfig


def test_defaults_and_config_files_validate():
    validate(LIDAR_PARAMETERS, {}, LIDAR_RULES)
    validate(UWB_PARAMETERS, {}, UWB_RULES)
    lidar_file = load_ros_params_file(config_file("lidar_sim.yaml", "uwb_lidar_sim"), "lidar_sim")
    uwb_file = load_ros_params_file(config_file("uwb_sim.yaml", "uwb_lidar_sim"), "uwb_sim")
    lidar = validate(LIDAR_PARAMETERS, lidar_file, LIDAR_RULES)
    uwb = validate(UWB_PARAMETERS, uwb_file, UWB_RULES)
    assert lidar["beam_count"] == 360 and lidar["range_min_m"] < lidar["range_max_m"]
    assert anchors_xy(uwb).tolist()[:3] == [[0.0, 0.0], [15.5, 0.0], [0.0, 25.0]]


@pytest.mark.parametrize("values, message", [
    ({"range_min_m": 6.0, "range_max_m": 5.0}, "range_min_m .* must be smaller than range_max_m"),
    ({"rate_hz": 0.0}, "rate_hz: 0.0 is below the minimum"),
    ({"beam_count": 2}, "beam_count"),
])
def test_bad_lidar_values_are_refused(values, message):
    with pytest.raises(ParameterError, match=message):
        validate(LIDAR_PARAMETERS, values, LIDAR_RULES)


@pytest.mark.parametrize("values, message", [
    ({"anchor_names": ["A", "B"], "anchor_x_m": [0.0, 1.0], "anchor_y_m": [0.0, 0.0]}, "at least 3"),
    ({"anchor_x_m": [0.0, 1.0, 2.0], "anchor_y_m": [0.0, 0.0, 0.0]}, "collinear"),
    ({"anchor_x_m": [0.0, 15.5]}, "same length"),
    ({"anchor_names": ["A", "A", "C"]}, "unique"),
    ({"nlos_bias_min_m": 0.9, "nlos_bias_max_m": 0.8}, "must not exceed"),
    ({"dropout_probability": 1.5}, "dropout_probability"),
])
def test_bad_uwb_values_are_refused(values, message):
    with pytest.raises(ParameterError, match=message):
        validate(UWB_PARAMETERS, values, UWB_RULES)


def test_the_model_configs_are_the_declaration_no_second_copy_of_the_defaults():
    assert build(UwbConfig, validate(UWB_PARAMETERS, {}, UWB_RULES)) == UwbConfig()
    assert build(LidarConfig, validate(LIDAR_PARAMETERS, {}, LIDAR_RULES)) == LidarConfig()
    assert UwbConfig().dropout_probability == 0.02  # the value config/uwb_sim.yaml and the nodes use
    assert not any(spec.live for spec in UWB_PARAMETERS + LIDAR_PARAMETERS)  # the models are built once
