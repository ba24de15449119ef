# Where every magnet unit is at the start of a simulation step, published by the dynamics
# node; the force node combines it with the track excitation of the same step.
# One entry per unit, order as RunConfig.unit_names.
std_msgs/Header header          # stamp: simulated time of `step`; frame_id: "world"
uint64 step                     # step index k
float64[] height                # m, magnet face above the smooth track plate (the gap without irregularity)
float64[] vertical_velocity     # m/s, + up
float64[] lateral               # m, lateral displacement from trim, + left
float64[] lateral_velocity      # m/s
float64[] relative_velocity     # m/s, magnet vertical velocity relative to its damping plates
