"""From sensors to obstacles and pose: scan to points, the obstacle tracker (V_obs, a_obs of Eqs 23-26), UWB + odometry pose fusion."""
