"""`ros2 param get|set NODE NAME [VALUE]` where the ROS 2 CLI is not installed: the steps of
ros2param's `get` and `set` verbs (ros2cli 0.32, Jazzy), with their habits and output.

The value is typed by its YAML spelling with rclpy's `get_parameter_value`, the function
the CLI imports (so `50` is an INTEGER, `50.0` a DOUBLE, `true` a BOOL); the parameter
client waits 5 s for the services and then for the answer without a timeout, as the CLI
does (the caller's subprocess timeout is what ends a call that is never answered). Prints
what the CLI prints: "Set parameter successful" / "Setting parameter failed: REASON" (on
stderr, exit status 1), "Double value is: 50.0".

Usage: python ros2_param.py get|set NODE NAME [VALUE]
"""

from __future__ import annotations

import sys

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType
from rclpy.parameter import get_parameter_value
from rclpy.parameter_client import AsyncParameterClient

LABELS = {
    ParameterType.PARAMETER_BOOL: ("Boolean value is:", "bool_value"),
    ParameterType.PARAMETER_INTEGER: ("Integer value is:", "integer_value"),
    ParameterType.PARAMETER_DOUBLE: ("Double value is:", "double_value"),
    ParameterType.PARAMETER_STRING: ("String value is:", "string_value"),
}


def main(argv: list[str]) -> int:
    verb, node_name, name = argv[:3]
    rclpy.init(args=[])
    node = rclpy.create_node("_ros2cli_param")
    client = AsyncParameterClient(node, node_name)
    if not client.wait_for_services(timeout_sec=5.0):
        print(f"Wait for service timed out waiting for parameter services for node {node_name}", file=sys.stderr)
        return 1
    if verb == "set":
        parameter = Parameter()
        parameter.name = name
        parameter.value = get_parameter_value(string_value=argv[3])
        future = client.set_parameters([parameter])  # ros2param passes the message
        rclpy.spin_until_future_complete(node, future)
        result = future.result().results[0]
        if not result.successful:
            print("Setting parameter failed" + (f": {result.reason}" if result.reason else ""), file=sys.stderr)
            return 1
        print("Set parameter successful" + (f": {result.reason}" if result.reason else ""))
        return 0
    get = client.get_parameters([name])
    rclpy.spin_until_future_complete(node, get)
    value = get.result().values[0]
    label, field = LABELS[value.type]
    print(label, getattr(value, field))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
