# Electromagnetic forces on each magnet unit at one step, with their local derivatives,
# published by the force node. Order as RunConfig.unit_names.
std_msgs/Header header          # stamp: simulated time of `step`; frame_id: "world"
uint64 step                     # the step of the UnitKinematics and TrackExcitation these are for
float64 speed                   # m/s, forward speed
float64[] gap                   # m, magnet face to track plate, + clear
float64[] gap_rate              # m/s
float64[] lift                  # N, on the magnet, + up
float64[] lift_dgap             # N/m
float64[] drag                  # N, against the travel
float64[] drag_dgap             # N/m
float64[] lateral               # N, + left, from the lateral velocity relative to the track
float64[] lateral_damping       # N s/m, lateral = -lateral_damping * lateral velocity
float64[] damping               # N, vertical force of the end damping plates on the magnet
float64[] damping_drelative_speed  # N s/m, d(damping)/d(relative velocity), <= 0 near rest
float64[] track_vertical_velocity  # m/s, vertical rate of the track under the unit (for the in-step linearisation)
