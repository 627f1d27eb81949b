"""The (config file, overrides) pair every entry point takes, in the form the
C++ core's ResolveConfig reads (the CLI's --config and --set), and the checks
of the other arguments the core takes: a wrong type or value is a
pathfollow.Error naming the argument, never a conversion error of the
bindings (docs/reliability.md, "The Python package: threads and bad calls")."""

import math
import os

import numpy as np

from . import _core


def _value_text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _type_name(value):
    return type(value).__name__


def file_arg(what, value, allow_none=True):
    """A file or folder name as bytes of the file system's encoding (so a
    name that is not UTF-8 reaches the file system unchanged); b"" for None."""
    if value is None and allow_none:
        return b""
    try:
        name = os.fspath(value)
    except TypeError:
        raise _core.Error(f"{what}: expected a file name (str, bytes or os.PathLike), got {_type_name(value)}") from None
    if isinstance(name, str):
        try:
            name = os.fsencode(name)
        except UnicodeEncodeError:
            raise _core.Error(f"{what} {name!r}: not a name the file system can hold") from None
    if b"\0" in name:
        raise _core.Error(f"{what} {name!r}: a file name cannot contain a NUL byte")
    return name


def text_arg(what, value):
    """A str (or bytes) as the UTF-8 bytes the core reads; a lone surrogate
    is kept as its bytes, which the core's message then shows escaped."""
    if isinstance(value, bytes):
        return value
    if not isinstance(value, str):
        raise _core.Error(f"{what}: expected a string, got {_type_name(value)}")
    return value.encode("utf-8", "surrogatepass")


def int_arg(what, value, low=None, high=None):
    """An integer argument (an int or a numpy integer, not a bool or a
    float) in [low, high]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise _core.Error(f"{what} = {value!r}: must be an integer, got {_type_name(value)}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        bounds = f"[{low if low is not None else '-inf'}, {high if high is not None else 'inf'}]"
        raise _core.Error(f"{what} = {v}: must be in {bounds}")
    return v


def float_arg(what, value):
    """A finite real number."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise _core.Error(f"{what} = {value!r}: must be a number, got {_type_name(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise _core.Error(f"{what} = {v}: must be finite")
    return v


def config_args(config=None, overrides=None, extra=()):
    """(b"" or the file name, [b"section.key=value", ...])."""
    file = file_arg("config", config)
    if overrides is None:
        sets = []
    elif isinstance(overrides, (str, bytes)):
        sets = [text_arg("overrides", overrides)]
    elif hasattr(overrides, "items"):
        sets = []
        for key, value in overrides.items():
            if not isinstance(key, str):
                raise _core.Error(f"overrides: a key must be a string 'section.key', got {_type_name(key)}")
            if not isinstance(value, (bool, int, float, str, np.integer, np.floating)):
                raise _core.Error(f"overrides[{key!r}]: expected a bool, number or string, got {_type_name(value)}")
            sets.append(text_arg("overrides", f"{key}={_value_text(value)}"))
    else:
        try:
            items = list(overrides)
        except TypeError:
            raise _core.Error("overrides: expected a dict {'section.key': value} or a list of 'section.key=value' "
                              f"strings, got {_type_name(overrides)}") from None
        sets = [text_arg("overrides", s) for s in items]
    return file, sets + [text_arg("overrides", s) for s in extra]


def path_seed_count(path_seeds):
    """The path_seeds argument as the core takes it (0: no cache)."""
    if path_seeds is None:
        return 0
    if isinstance(path_seeds, (bool, np.bool_)) or not isinstance(path_seeds, (int, np.integer)) or path_seeds < 1:
        raise _core.Error(f"path_seeds = {path_seeds!r}: must be None or a positive integer")
    return int_arg("path_seeds", path_seeds, 1, 2**64 - 1)
