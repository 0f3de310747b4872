# bag_recorder (iapf_bringup.bags.recorder_node): ros2 bag record -s mcap, for this stack. Parameters: recorder.py.
bag_recorder:
  ros__parameters:
    use_sim_time: true
    output_dir: bags
    bag_name: ""                 # empty: rosbag2_YYYY_MM_DD-HH_MM_SS
    topics: ""                   # empty (and empty topics_regex): every topic
    topics_regex: ""
    exclude_regex: "/(rosout|parameter_events)"
    max_bag_size_bytes: 0        # 0: no split by size
    max_bag_duration_s: 0.0      # 0: no split by sim-time duration
    chunk_size_bytes: 1048576
    chunk_flush_period_s: 1.0
    compression: zstd
    discovery_period_s: 0.5
