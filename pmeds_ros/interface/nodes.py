"""The rig's node processes: what the orchestrator starts, in start order.

A new node is one module in `pmeds_ros/nodes/` (a `RigNode` run by `run_node`), one row
here, and its topics in `topics.py` with the node's name as their publisher.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class NodeSpec:
    name: str  # the ROS node name (in topics.NAMESPACE) and the orchestrator's key
    module: str  # python -m MODULE runs it
    # Nodes off the lockstep's critical path (listeners, and the track node, which
    # publishes a block ahead) run at a lower CPU priority, so that on a machine with few
    # cores the dynamics and force nodes are not preempted by them; they catch up while
    # those wait.
    niceness: int = 0
    optional: bool = False  # started only when asked for (the example controller, the scene)


NODES: tuple[NodeSpec, ...] = (
    NodeSpec("recorder", "pmeds_ros.nodes.recorder_node", niceness=10),
    NodeSpec("metrics", "pmeds_ros.nodes.metrics_node", niceness=10),
    NodeSpec("track", "pmeds_ros.nodes.track_node", niceness=5),
    NodeSpec("forces", "pmeds_ros.nodes.force_node"),
    NodeSpec("controller", "pmeds_ros.nodes.skyhook_node", optional=True),
    NodeSpec("scene", "pmeds_ros.nodes.scene_node", niceness=10, optional=True),  # run --scene
    NodeSpec("dynamics", "pmeds_ros.nodes.dynamics_node"),
)
BY_NAME = {n.name: n for n in NODES}
