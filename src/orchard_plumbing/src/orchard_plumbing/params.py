"""Table-driven parameter reading for the workspace's Python nodes and configuration dataclasses.

A node's parameters are one dataclass (the table): each field is a parameter, its default the one
default of that parameter (the YAML under config/ documents the same value), and ``param()`` puts
its kind, range, choices and a short doc in the field's metadata. ``read_params(Table, values)``
builds the table from a dict (``rospy.get_param("~", {})``) and refuses, naming the key:

* an unknown (misspelt) key, listing the known ones;
* a value of the wrong type: bool is not int, int is accepted for float, a numeric string is not
  a number (roslaunch already types ``<param value="2"/>``);
* a number outside its range, a value outside its choices.

A field whose kind is another table is read from the nested dict of the same name (``~detector/*``),
a field of kind ``dict`` is passed through whole (a block parsed by its own dataclass). ROS-free.
"""
import dataclasses
import math

_NUMBER_KINDS = (int, float)


class ConfigError(ValueError):
    """A bad parameter: the message names it, its value and what is allowed."""

    def __init__(self, param, value, allowed):
        self.param = param
        self.value = value
        self.allowed = allowed
        super().__init__("invalid parameter '%s' = %r: allowed %s" % (param, value, allowed))


class UnknownParameterError(ConfigError):
    """A key that no field of the table has: usually a typo in a launch file or YAML."""

    def __init__(self, param, value, known):
        self.known = sorted(known)
        ValueError.__init__(self, "unknown parameter '%s' (= %r); known: %s" % (param, value, ", ".join(self.known)))
        self.param, self.value, self.allowed = param, value, "one of the known parameters"


def is_number(value):
    """A finite int or float, not a bool."""
    return isinstance(value, _NUMBER_KINDS) and not isinstance(value, bool) and math.isfinite(value)


def _bounds_text(low, high, low_open, high_open):
    return "%s%s, %s%s" % ("(" if low_open else "[", "-inf" if low is None else low,
                           "inf" if high is None else high, ")" if high_open else "]")


def check_range(param, value, low=None, high=None, low_open=False, high_open=False):
    """Raise ConfigError unless value is a finite number with low <(=) value <(=) high (None = unbounded)."""
    allowed = _bounds_text(low, high, low_open, high_open)
    if not is_number(value):
        raise ConfigError(param, value, "a finite number in " + allowed)
    if low is not None and (value < low or (low_open and value == low)):
        raise ConfigError(param, value, allowed)
    if high is not None and (value > high or (high_open and value == high)):
        raise ConfigError(param, value, allowed)
    return value


def check_int(param, value, low=None, high=None):
    """Raise ConfigError unless value is an integer within [low, high]; an integral float becomes int."""
    allowed = "an integer in " + _bounds_text(low, high, False, False)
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


def refuse_unknown(known, values, prefix="", ignore=()):
    """Raise UnknownParameterError for the first key of values that is not in known (nor in ignore)."""
    unknown = sorted(set(values) - set(known) - set(ignore))
    if unknown:
        raise UnknownParameterError(prefix + unknown[0], values[unknown[0]], known)


def dataclass_from_dict(cls, values, prefix=""):
    """Build dataclass ``cls`` from a dict, refusing unknown keys by name; missing keys keep the
    dataclass defaults. Types and ranges are the dataclass's own business (its __post_init__)."""
    refuse_unknown([f.name for f in dataclasses.fields(cls)], values, prefix)
    return cls(**values)


def param(default, doc="", kind=None, low=None, high=None, low_open=False, high_open=False, choices=None,
          required=False):
    """A table field: ``default`` is the parameter's one default (a list or dict is copied per instance).

    kind: bool, int, float, str, list, dict or a table (dataclass); None = the type of the default.
    low / high (+ low_open / high_open): the range of a number; choices: the allowed values.
    required: the parameter has no default (pass None and its kind): read_params refuses its absence.
    """
    if kind is None:
        kind = type(default)
    meta = dict(kind=kind, doc=doc, low=low, high=high, low_open=low_open, high_open=high_open, choices=choices,
                required=required)
    if dataclasses.is_dataclass(kind):
        return dataclasses.field(default_factory=kind, metadata=meta)
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _kind_of(f):
    kind = f.metadata.get("kind")
    if kind is not None:
        return kind
    if f.default is not dataclasses.MISSING:
        return type(f.default)
    return f.default_factory().__class__


def _check_value(name, value, f):
    """The value of field f, type and range checked (int widened to float)."""
    kind, meta = _kind_of(f), f.metadata
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(name, value, "true or false")
    elif kind is int:
        value = check_int(name, value, meta.get("low"), meta.get("high"))
    elif kind is float:
        if not is_number(value):
            raise ConfigError(name, value, "a finite number in " + _bounds_text(
                meta.get("low"), meta.get("high"), meta.get("low_open", False), meta.get("high_open", False)))
        value = float(value)
        check_range(name, value, meta.get("low"), meta.get("high"), meta.get("low_open", False),
                    meta.get("high_open", False))
    elif kind in (str, list, dict):
        if not isinstance(value, kind):
            raise ConfigError(name, value, {str: "a string", list: "a list", dict: "a mapping"}[kind])
    else:
        raise TypeError("field %s: unsupported kind %r" % (name, kind))
    if meta.get("choices") is not None:
        check_choice(name, value, meta["choices"])
    return value


def read_params(table, values, prefix="", ignore=()):
    """An instance of dataclass ``table`` from the dict ``values`` (missing keys: the field defaults).

    Unknown keys, wrong types and values out of range raise ConfigError naming ``prefix + key``;
    keys in ``ignore`` are skipped (parameters another reader owns).
    """
    if values is None:
        values = {}
    if not isinstance(values, dict):
        raise ConfigError(prefix.rstrip("/") or "~", values, "a mapping of parameters")
    fields = {f.name: f for f in dataclasses.fields(table)}
    refuse_unknown(fields, values, prefix, ignore)
    for name, f in fields.items():
        if f.metadata.get("required") and name not in values:
            raise ConfigError(prefix + name, None, "a value: the parameter is required (%s)" % f.metadata.get("doc"))
    kwargs = {}
    for name, value in values.items():
        if name in ignore:
            continue
        f = fields[name]
        kind = _kind_of(f)
        if dataclasses.is_dataclass(kind):
            kwargs[name] = read_params(kind, value, prefix + name + "/")
        else:
            kwargs[name] = _check_value(prefix + name, value, f)
    return table(**kwargs)


def defaults(table):
    """The table's defaults as a nested dict (what the documenting YAML must hold)."""
    return dataclasses.asdict(table())


def describe(table, prefix=""):
    """One line per parameter: name, kind, default, range or choices, doc (for --help and READMEs)."""
    lines = []
    for f in dataclasses.fields(table):
        kind, meta = _kind_of(f), f.metadata
        if dataclasses.is_dataclass(kind):
            lines.extend(describe(kind, prefix + f.name + "/"))
            continue
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if meta.get("required"):
            default = "required"
        limits = ""
        if meta.get("choices") is not None:
            limits = " one of " + ", ".join(map(str, meta["choices"]))
        elif meta.get("low") is not None or meta.get("high") is not None:
            limits = " in " + _bounds_text(meta.get("low"), meta.get("high"), meta.get("low_open", False),
                                           meta.get("high_open", False))
        lines.append("%s%s (%s, default %s%s) %s" % (prefix, f.name, kind.__name__, default if meta.get("required")
                                                    else repr(default), limits,
                                                    meta.get("doc", "")))
    return lines
