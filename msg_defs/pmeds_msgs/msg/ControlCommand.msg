# Actuator command from an external controller for one step.
std_msgs/Header header          # stamp: simulated time of `step`; frame_id: "world"
uint64 step                     # step index k; in lockstep the dynamics waits for this step
float64[] force                 # N, vertical force on each magnet unit, + up; the reaction acts
                                # on the body carrying it. Order as RunConfig.unit_names.
