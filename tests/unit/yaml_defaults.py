"""The check every config test shares: a YAML file documents exactly the code's defaults."""
import pytest


def check_documented(documented, defaults):
    """Assert ``documented`` (a loaded YAML mapping) has exactly the keys and values of
    ``defaults``; floats within 1e-6, everything else equal and of the same type."""
    assert set(documented) == set(defaults)
    for key, value in defaults.items():
        if isinstance(value, float):
            assert documented[key] == pytest.approx(value, rel=1e-6), key
        else:
            assert documented[key] == value, key
            assert type(documented[key]) is type(value), key
