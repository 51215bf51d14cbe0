"""Each node's parameters from one declarative table: default, description, range, read-only.

A node declares its table (`declare`), validates the values with its own checks, whose messages
say what was wrong and what is valid, and then gives every parameter its full descriptor
(`describe`): the description, the range of a number (of each element of a list of numbers), and
`read_only` for what is fixed at start-up. So `ros2 param describe` tells a user what each one
is, and rclpy refuses a change of a fixed one, or a number out of its range, before the node's own
set-parameters callback sees it. Ranges go on only after the node's checks, so a bad value given
at start gets the node's own message rather than rclpy's.
"""

from __future__ import annotations

import dataclasses
from typing import Any


@dataclasses.dataclass(frozen=True)
class Spec:
    """One parameter: its default, what it is, its range (numbers, and each element of a list of
    numbers; None: not a number), and whether it is fixed once the node has started."""

    default: Any
    description: str
    range: tuple | None = None
    read_only: bool = True
    dynamic_typing: bool = False

    @property
    def high(self):
        """The top of the range: the largest valid value (None: not a number)."""
        return None if self.range is None else self.range[1]


# rclpy declares use_sim_time itself and may switch the clock at run time, as in every ROS node
USE_SIM_TIME = Spec(False, "take the time from /clock (the simulator's) instead of the system clock", read_only=False)


def declare(node, specs: dict) -> dict:
    """Declare each parameter of `specs` ({name: Spec}) with its description; {name: value}."""
    from rcl_interfaces.msg import ParameterDescriptor

    values = {}
    for name, spec in specs.items():
        d = ParameterDescriptor(description=spec.description, dynamic_typing=spec.dynamic_typing)
        values[name] = node.declare_parameter(name, spec.default, d).value
    return values


def descriptor(name: str, spec: Spec, type_: int):
    """The full ParameterDescriptor of `spec` for a parameter of rcl type `type_`."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType

    d = ParameterDescriptor(
        name=name,
        type=type_,
        description=spec.description,
        read_only=spec.read_only,
        dynamic_typing=spec.dynamic_typing,
    )
    if spec.range is not None:
        low, high = spec.range
        if type_ in (ParameterType.PARAMETER_INTEGER, ParameterType.PARAMETER_INTEGER_ARRAY):
            d.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=0)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
        if type_ in (ParameterType.PARAMETER_INTEGER_ARRAY, ParameterType.PARAMETER_DOUBLE_ARRAY):
            d.additional_constraints = f"each element in [{low:g}, {high:g}]"
    return d


def describe(node, specs: dict) -> None:
    """Give each parameter of `specs`, and use_sim_time, its full descriptor (after the node's checks)."""
    for name, spec in {**specs, "use_sim_time": USE_SIM_TIME}.items():
        node.set_descriptor(name, descriptor(name, spec, node.describe_parameter(name).type))


def value_text(value) -> str:
    """A value as the parameter tables show it: lists in brackets, numbers in their shortest form."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(value_text(v) for v in value) + "]"
    return str(value)


def code(value) -> str:
    """A value as code in a Markdown cell; none (an empty text) as a dash."""
    return "–" if value == "" else f"`{value_text(value)}`"


def markdown_cell(text: str) -> str:
    """`text` safe in a Markdown table cell: its bars and angle brackets escaped."""
    return text.replace("|", "\\|").replace("<", "&lt;").replace(">", "&gt;")


def markdown_table(specs: dict) -> str:
    """The Markdown table of `specs` ({name: Spec}): default, range, fixed or changeable, meaning;
    what docs/nodes.md shows, made from the table the node declares so that it cannot drift."""
    rows = ["| parameter | default | range | at run time | meaning |", "|---|---|---|---|---|"]
    for name, spec in specs.items():
        span = "–" if spec.range is None else f"[{value_text(spec.range[0])}, {value_text(spec.range[1])}]"
        when = "fixed" if spec.read_only else "changeable"
        rows.append(f"| `{name}` | {code(spec.default)} | {span} | {when} | {markdown_cell(spec.description)} |")
    return "\n".join(rows) + "\n"
