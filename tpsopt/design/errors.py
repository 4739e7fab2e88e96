"""Reading primitives: :class:`ConfigError` and the checks every file reader and design change
uses. Every message is one line: the key path (``pulleys[1].at``) and what is allowed there."""

from __future__ import annotations

import math

from tpsopt.design import keypaths


class ConfigError(ValueError):
    """A design or problem file that cannot be used; the message names the key path."""

    def __init__(self, path: str, message: str):
        self.path = path
        super().__init__(f"{path}: {message}" if path else message)


def check_keys(data, path, allowed, required=()):
    if not isinstance(data, dict):
        raise ConfigError(path, f"must be a mapping with keys {', '.join(allowed)}; got {show(data)}")
    for key in data:
        if key not in allowed:
            raise ConfigError(keypaths.join(path, key), f"unknown key; allowed here: {', '.join(allowed)}")
    for key in required:
        if key not in data:
            raise ConfigError(keypaths.join(path, key), "is required")


def show(value):
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def number(value, path, *, positive=False, minimum=None, maximum=None):
    """A finite real number (not a bool), optionally > 0 or within [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(path, f"must be a number; got {show(value)}")
    value = float(value)
    if positive and value <= 0:
        raise ConfigError(path, f"must be greater than 0; got {value:g}")
    if minimum is not None and value < minimum:
        raise ConfigError(path, f"must be at least {minimum:g}; got {value:g}")
    if maximum is not None and value > maximum:
        raise ConfigError(path, f"must be at most {maximum:g}; got {value:g}")
    return value


def numbers(value, path, count, **kw):
    if isinstance(value, int | float) and not isinstance(value, bool) and count == 3:
        value = [value] * 3
    if not isinstance(value, list | tuple) or len(value) != count:
        raise ConfigError(path, f"must be a list of {count} numbers; got {show(value)}")
    return tuple(number(v, f"{path}[{i}]", **kw) for i, v in enumerate(value))


def choice(value, path, allowed):
    if value not in allowed:
        raise ConfigError(path, f"must be one of {', '.join(allowed)}; got {show(value)}")
    return value
