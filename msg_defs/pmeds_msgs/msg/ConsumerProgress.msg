# How far a consumer of the rig's data (the metrics node, the recorder) has processed,
# published every few blocks. The dynamics runs at most a credit of steps ahead of the
# slowest consumer, so that no keep-last queue can overflow and drop a message.
std_msgs/Header header          # stamp: simulated time of `step`; frame_id: "world"
string consumer                 # the consumer's node name
uint64 step                     # every step up to and including this one has been processed
