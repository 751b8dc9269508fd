"""params: a table read from a dict; unknown keys, wrong types and values out of range refused by name."""
from dataclasses import dataclass

import pytest

from orchard_plumbing.params import (ConfigError, UnknownParameterError, dataclass_from_dict, defaults, describe,
                                     param, read_params)


@dataclass
class Inner:
    size: int = param(416, "input side", low=32)


@dataclass
class Table:
    threads: int = param(2, "CPU threads", low=1)
    rate: float = param(0.5, "Hz", low=0.0, low_open=True, high=10.0)
    enabled: bool = param(True, "on or off")
    mode: str = param("fast", "speed", choices=("fast", "slow"))
    names: list = param(["a"], "a list")
    block: dict = param({}, "parsed by another dataclass")
    inner: Inner = param(None, kind=Inner)


def test_missing_keys_take_the_field_defaults():
    t = read_params(Table, {})
    assert (t.threads, t.rate, t.enabled, t.mode, t.names, t.block, t.inner.size) == (2, 0.5, True, "fast", ["a"],
                                                                                       {}, 416)
    assert read_params(Table, None) == Table()
    assert defaults(Table) == {"threads": 2, "rate": 0.5, "enabled": True, "mode": "fast", "names": ["a"],
                               "block": {}, "inner": {"size": 416}}


def test_list_defaults_are_not_shared():
    a, b = Table(), Table()
    a.names.append("b")
    assert b.names == ["a"]


def test_unknown_key_is_named_with_the_known_ones():
    with pytest.raises(UnknownParameterError) as err:
        read_params(Table, {"thread": 3}, prefix="~")
    assert err.value.param == "~thread"
    text = str(err.value)
    assert "~thread" in text and "threads" in text and "rate" in text
    assert isinstance(err.value, ConfigError) and isinstance(err.value, ValueError)


def test_ignored_keys_are_left_to_their_own_reader():
    assert read_params(Table, {"node": {"x": 1}}, ignore=("node",)) == Table()


def test_nested_table_is_read_with_its_prefix():
    assert read_params(Table, {"inner": {"size": 64}}).inner.size == 64
    with pytest.raises(UnknownParameterError) as err:
        read_params(Table, {"inner": {"sise": 64}}, prefix="~")
    assert err.value.param == "~inner/sise"
    with pytest.raises(ConfigError) as err:
        read_params(Table, {"inner": {"size": 16}}, prefix="~")
    assert err.value.param == "~inner/size"


@pytest.mark.parametrize("key, value", [
    ("threads", True),        # bool is not int
    ("threads", "2"),         # numeric strings are refused
    ("threads", 2.5),
    ("threads", 0),           # out of range
    ("rate", "0.5"),
    ("rate", False),
    ("rate", 0.0),            # open lower bound
    ("rate", 11),
    ("rate", float("nan")),
    ("enabled", 1),
    ("enabled", "true"),
    ("mode", "medium"),
    ("mode", 3),
    ("names", "a"),
    ("block", [1]),
])
def test_bad_values_are_refused_by_name(key, value):
    with pytest.raises(ConfigError) as err:
        read_params(Table, {key: value}, prefix="~")
    assert err.value.param == "~" + key
    assert "~" + key in str(err.value)


def test_int_is_accepted_for_float_and_integral_float_for_int():
    t = read_params(Table, {"rate": 2, "threads": 4.0})
    assert t.rate == 2.0 and isinstance(t.rate, float)
    assert t.threads == 4 and isinstance(t.threads, int)


def test_a_non_mapping_is_refused():
    with pytest.raises(ConfigError):
        read_params(Table, {"inner": 3})
    with pytest.raises(ConfigError):
        read_params(Table, [1, 2])


def test_dataclass_from_dict_refuses_unknown_keys():
    assert dataclass_from_dict(Inner, {"size": 64}).size == 64
    with pytest.raises(UnknownParameterError) as err:
        dataclass_from_dict(Inner, {"sizes": 64}, prefix="det/")
    assert err.value.param == "det/sizes" and "size" in str(err.value)


def test_describe_lists_every_parameter():
    lines = describe(Table)
    assert len(lines) == 7
    assert lines[0].startswith("threads (int, default 2 in [1, inf]) CPU threads")
    assert lines[-1].startswith("inner/size (int, default 416")


@dataclass
class WithRequired:
    length: float = param(None, "m, field length", kind=float, required=True, low=0.0, low_open=True)
    speed: float = param(2.0, "m/s")


def test_a_required_parameter_must_be_given():
    assert read_params(WithRequired, {"length": 5}).length == 5.0
    with pytest.raises(ConfigError) as err:
        read_params(WithRequired, {"speed": 1.0}, prefix="~")
    assert err.value.param == "~length" and "required" in str(err.value)
    assert describe(WithRequired)[0].startswith("length (float, default required in (0.0, inf]) m, field length")
