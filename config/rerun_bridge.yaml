# rerun_bridge (iapf_bringup.bags.rerun_bridge) and bag_to_rrd: one mapping. Parameters: rerun_mapping.py, rerun_bridge.py.
# The robot radius, laser mount and the heat map's potential come from config/iapf_planner.yaml.
rerun_bridge:
  ros__parameters:
    use_sim_time: true
    rrd_path: bags/              # a directory ending in '/': bags/rerun_<date>.rrd; empty: no file
    viewer_url: ""               # e.g. rerun+http://127.0.0.1:9876/proxy
    spawn_viewer: false
    path_period_s: 0.5
    heatmap_period_s: 2.0        # sim s between heat maps of the planner's potential
    heatmap_resolution_m: 0.25
    heatmap_half_extent_m: 6.0
