"""The node graph's interface, free of ROS imports: the table of topics (topics), numpy <->
message field conversion (convert), the lockstep protocol of the dynamics (lockstep), the
status lines from node processes to the orchestrator (status) and exit codes
(exit_codes). Nodes, the orchestrator, the recorder and the analysis all read these."""
