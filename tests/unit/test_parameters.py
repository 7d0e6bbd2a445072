"""caa_mi.parameters.build_parameters: what a node's read_parameters and the lockstep trial
both build a parameter dataclass with."""
from dataclasses import dataclass

import pytest

from caa_mi.parameters import build_parameters


@dataclass
class Example:
    rate: float = 10.0
    count: int = 3
    enabled: bool = True
    name: str = "a"

    def validate(self):
        if not self.rate > 0:
            raise ValueError("parameter rate = %r is out of range: it must be > 0" % self.rate)
        return self


def test_values_are_typed_as_the_defaults_and_unset_ones_default():
    values = {"rate": 5, "count": "7"}
    built = build_parameters(Example, lambda name, default: values.get(name, default))
    assert built == Example(rate=5.0, count=7, enabled=True, name="a")
    assert isinstance(built.rate, float)


def test_a_prefix_names_the_values_and_overrides_win():
    values = {"laser_rate": 20.0, "laser_name": "b", "rate": 99.0}
    built = build_parameters(Example, lambda name, default: values.get(name, default),
                             prefix="laser_", name="c")
    assert (built.rate, built.name) == (20.0, "c")


@pytest.mark.parametrize("values,message", [
    ({"enabled": "false"}, "parameter ~laser_enabled = 'false': expected true or false"),
    ({"count": "many"}, "parameter ~laser_count = 'many': expected a int"),
    ({"rate": -1.0}, "parameter ~laser_rate = -1.0 is out of range: it must be > 0"),
])
def test_a_bad_value_is_named_with_the_marker_and_prefix(values, message):
    prefixed = {"laser_" + k: v for k, v in values.items()}
    with pytest.raises(ValueError) as raised:
        build_parameters(Example, lambda name, default: prefixed.get(name, default),
                         prefix="laser_", marker="~")
    assert str(raised.value) == message
