# Progress and health of a run, published by the dynamics node: STARTING once when its
# topics are connected (before simulated time moves), RUNNING at the start and at 10 Hz of
# simulated time, then DONE or FAILED.
uint8 STARTING=0
uint8 RUNNING=1
uint8 DONE=2
uint8 FAILED=3
std_msgs/Header header          # stamp: simulated time of `step`; frame_id: "world"
uint64 step                     # the step the dynamics has reached: 0 while STARTING, RunConfig.n_steps at DONE
uint8 state                     # one of the constants above
float64 real_time_factor        # simulated seconds per wall-clock second so far
uint32 rejected_commands        # ControlCommand messages rejected: wrong size, a non-finite force, or |force| > run.max_command
string message                  # human-readable reason for FAILED, or a warning
