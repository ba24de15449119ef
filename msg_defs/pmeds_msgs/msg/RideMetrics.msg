# Ride metrics per measuring point, published by the metrics node (transient local when final).
# Lateral entries are NaN at points without lateral motion (the single-unit rig).
std_msgs/Header header          # stamp: simulated time of `step`; frame_id: "world"
uint64 step                     # last step included
bool final                      # true: over the whole run after the settling time
float64 duration                # s, signal length the metrics cover
string[] location               # measuring point of each entry, e.g. "body_front", "bogie1", "b1_fl"
float64[] sperling_vertical     # Sperling ride index W (seed Eqs. 8-9), vertical weighting
float64[] sperling_lateral      # W, lateral weighting
float64[] rms_vertical_acceleration   # m/s^2
float64[] peak_vertical_acceleration  # m/s^2, largest |a|
float64[] max_vertical_displacement   # m, largest |z| from trim
float64[] weighted_rms_vertical       # m/s^2, Wb-weighted (EN 12299 / ISO 2631-4)
float64[] rms_lateral_acceleration    # m/s^2
float64[] peak_lateral_acceleration   # m/s^2
float64[] max_lateral_displacement    # m
float64[] weighted_rms_lateral        # m/s^2, Wd-weighted (EN 12299 / ISO 2631-1)
