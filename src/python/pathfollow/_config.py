"""The (config file, overrides) pair every entry point takes, in the form the
C++ core's ResolveConfig reads (the CLI's --config and --set)."""

import os


def _value_text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def config_args(config=None, overrides=None, extra=()):
    """("" or the file name, ["section.key=value", ...])."""
    file = "" if config is None else os.fspath(config)
    if overrides is None:
        sets = []
    elif isinstance(overrides, str):
        sets = [overrides]
    elif hasattr(overrides, "items"):
        sets = [f"{key}={_value_text(value)}" for key, value in overrides.items()]
    else:
        sets = [str(s) for s in overrides]
    return file, sets + list(extra)


def path_seed_count(path_seeds):
    """The path_seeds argument as the core takes it (0: no cache)."""
    if path_seeds is None:
        return 0
    if not isinstance(path_seeds, int) or isinstance(path_seeds, bool) or path_seeds < 1:
        from . import _core
        raise _core.Error(f"path_seeds = {path_seeds!r}: must be None or a positive integer")
    return path_seeds
