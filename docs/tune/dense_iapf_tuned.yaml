# Planner parameters fitted by `tune --family dense --planner iapf --param k_rx=10:1000:log --param rho0_m=0.7:2.0 --param k_ax=20:2000:log --param S_m=0.35:0.9 --limit 20 --held-out-limit 30 --trials 30 --parallel 2 --jobs 1 --no-progress --out /work/scratch/tune_dense_iapf`
# (study dense_iapf, trial 26, training mean BARN 0.315); use with --ros-args --params-file or evaluate --params-file.
iapf_planner:
  ros__parameters:
    algorithm: iapf
    k_rx: 77.18680385291474
    rho0_m: 1.0335720639266115
    k_ax: 1865.622596611027
    S_m: 0.3545078850975878
