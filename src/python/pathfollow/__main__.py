"""`python -m pathfollow ARGS` (and the installed `pathfollow` command): the
pathfollow command-line tool, run by the same C++ entry point as the
`pathfollow` binary (docs/cli.md), with its output, errors and exit status."""

import os
import signal
import sys

from . import _core


def main(argv=None):
    """Runs `pathfollow ARGS` (default sys.argv[1:]) and returns its exit status."""
    args = sys.argv[1:] if argv is None else list(argv)
    words = [a if isinstance(a, bytes) else os.fsencode(a) for a in args]
    # The command writes to file descriptors 1 and 2 itself: what Python has
    # buffered goes first.
    sys.stdout.flush()
    sys.stderr.flush()
    # Ctrl-C stops a command as it stops the binary (train and sweep install
    # their own handler, which checkpoints); Python's handler comes back after.
    previous = signal.signal(signal.SIGINT, signal.SIG_DFL) if _in_main_thread() else None
    try:
        return _core.cli_main(words)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def _in_main_thread():
    import threading
    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
