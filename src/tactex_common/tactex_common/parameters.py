"""Parameter declaration with descriptors and range checks, so a bad value names itself at start-up."""

import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException


def declare(node, name, default, description, *, minimum=None, maximum=None):
    """Declare ``name`` read-only with a descriptor and return its value; raise ValueError when it is out of range.

    ``minimum``/``maximum`` bound numbers and, for arrays, every element; the bounds also go into the
    descriptor so tools can show them.
    """
    descriptor = ParameterDescriptor(description=description, read_only=True)
    if minimum is not None and maximum is not None and isinstance(default, (int, float)) \
            and not isinstance(default, bool):
        if isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(minimum), to_value=float(maximum))]
        else:
            descriptor.integer_range = [IntegerRange(from_value=int(minimum), to_value=int(maximum), step=1)]
    try:
        value = node.declare_parameter(name, default, descriptor).value
    except (InvalidParameterTypeException, InvalidParameterValueException) as error:
        raise ValueError(f"parameter '{name}': {error}") from None
    values = value if isinstance(value, (list, tuple)) else [value]
    for item in values:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            continue
        if not math.isfinite(item) or (minimum is not None and item < minimum) \
                or (maximum is not None and item > maximum):
            raise ValueError(f"parameter '{name}' = {value!r} is outside [{minimum}, {maximum}]")
    return value


def refuse_undeclared_overrides(node):
    """Raise ValueError naming the parameters a parameter file or ``-p`` gave ``node`` that it does not declare:
    a misspelt name would otherwise leave its default in force without a word."""
    # rclpy keeps a node's overrides in a private dict (Humble to Jazzy); no public call lists them.
    unknown = sorted(name for name in getattr(node, '_parameter_overrides', {}) if not node.has_parameter(name))
    if unknown:
        raise ValueError(f"node '{node.get_name()}' has no parameter {', '.join(repr(n) for n in unknown)} "
                         '(misspelt, or meant for another node)')
