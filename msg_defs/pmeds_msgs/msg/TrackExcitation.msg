# Track irregularity under each magnet unit for a run of consecutive simulation steps,
# published by the track node one message ahead of use. Arrays are rows x n_units,
# row-major (row i is step `step + i`); unit order as RunConfig.unit_names. A message covers
# a whole number of blocks of coupling_steps steps plus the next block's first step
# (consecutive messages share that boundary row, which the dynamics needs to interpolate
# the track linearly within a block's last step).
std_msgs/Header header          # stamp: simulated time of the first row's step; frame_id: "world" (the smooth guideway)
uint64 step                     # step of the first row, t = step * RunConfig.time_step
uint32 rows                     # steps covered: step .. step + rows - 1
float64[] vertical              # m, vertical irregularity under the unit, + up (closes the gap)
float64[] vertical_velocity     # m/s, its rate of change seen by the moving unit
float64[] lateral               # m, lateral irregularity, + left (REP 103)
float64[] lateral_velocity      # m/s
