"""Validation helpers shared by every configuration dataclass of the simulator.

A bad value raises ``ConfigError`` naming the parameter, the value and the allowed range, so a
launch fails at start with a message a user can act on.
"""
import math


class ConfigError(ValueError):
    """A configuration value outside its allowed range."""

    def __init__(self, param, value, allowed):
        self.param = param
        self.value = value
        self.allowed = allowed
        super().__init__("invalid parameter '%s' = %r: allowed %s" % (param, value, allowed))


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_range(param, value, low=None, high=None, low_open=False, high_open=False):
    """Raise ConfigError unless low <(=) value <(=) high (None = unbounded)."""
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    allowed = "%s%s, %s%s" % (lo, "-inf" if low is None else low, "inf" if high is None else high, hi)
    if not _is_number(value):
        raise ConfigError(param, value, "a finite number in " + allowed)
    if low is not None and (value < low or (low_open and value == low)):
        raise ConfigError(param, value, allowed)
    if high is not None and (value > high or (high_open and value == high)):
        raise ConfigError(param, value, allowed)
    return value


def check_int(param, value, low=None, high=None):
    """Raise ConfigError unless value is an integer within [low, high]."""
    allowed = "an integer in [%s, %s]" % ("-inf" if low is None else low, "inf" if high is None else high)
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ConfigError(param, value, allowed)
    if (low is not None and value < low) or (high is not None and value > high):
        raise ConfigError(param, value, allowed)
    return value


def check_choice(param, value, choices):
    """Raise ConfigError unless value is one of choices."""
    if value not in choices:
        raise ConfigError(param, value, "one of " + ", ".join(repr(c) for c in choices))
    return value


def dataclass_from_dict(cls, values, prefix=""):
    """Build dataclass ``cls`` from a dict, refusing unknown keys by name.

    Missing keys keep the dataclass defaults (the documented defaults of the YAML file).
    """
    import dataclasses
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ConfigError(prefix + unknown[0], values[unknown[0]],
                          "a known parameter of %s: %s" % (cls.__name__, ", ".join(sorted(names))))
    return cls(**values)
