"""The ``agv-mj`` command line: one module per command.

Every command checks its inputs and outputs first; a bad file or flag prints
one line per problem on stderr and exits with status 2, writing nothing.
Ctrl-C exits 130 with one line; a closed pipe ends quietly.
"""

from __future__ import annotations

import argparse
import errno
import functools
import os
import signal
import sys

from agv_mj.cli.progress import INTERRUPTED
from agv_mj.errors import EngineError, SpecError
from agv_mj.formats.files import INTERRUPT_SIGNALS

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_INTERNAL = 3

COMMANDS = (
    "models",
    "describe",
    "equations",
    "simulate",
    "mjcf",
    "compare",
    "track",
    "init_case",
    "view",
    "figures",
    "sweep",
    "sweep_plot",
    "import_urdf",
    "bench",
)


class Parser(argparse.ArgumentParser):
    """argparse with its errors as one line (what and where to look), exit 2, like every other bad input."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"error: command line: {message} (see {self.prog} --help)\n")


@functools.cache
def build_parser() -> argparse.ArgumentParser:
    """The command line's parser, built once per process (argparse keeps no state between ``parse_args`` calls; building
    its 14 commands' flags is most of what an in-process ``main`` costs)."""
    import importlib

    from agv_mj.version import __version__

    p = Parser(prog="agv-mj", description="Thesis AGV dynamics, analytic and in MuJoCo.")
    p.add_argument("--version", action="version", version=f"agv-mj {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"agv_mj.cli.{name}").register(sub)
    return p


def _drop_stdout() -> None:
    """Point stdout at /dev/null, so what is still buffered for a reader that is gone (or a full device) is dropped at exit."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no file descriptor (a captured stdout): nothing to drop
        pass


def _interrupt(signum, frame):
    INTERRUPTED.set()  # (raised again at the run's next progress report, should this one be lost)
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    INTERRUPTED.clear()
    previous = {s: signal.signal(s, _interrupt) for s in INTERRUPT_SIGNALS}
    try:
        args = build_parser().parse_args(argv)  # (inside: an interrupt while the commands load is one line too)
        rc = args.func(args)
        if sys.stdout is not None:  # None: started with stdout closed; print() then drops what it is given
            sys.stdout.flush()  # a full stdout (> /dev/full) fails here, inside the handlers below
        return rc
    except SpecError as e:
        for p in e.problems:
            print(f"error: {p}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except EngineError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted: nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except MemoryError:
        print("error: out of memory: shorten the run, lengthen output_dt_s, or run fewer variants at once", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # The reader went away (agv-mj ... | head): stop quietly, without Python's "Exception ignored" at exit.
        _drop_stdout()
        return 141
    except OSError as e:  # the environment, not agv-mj: a full disk or stdout (> /dev/full), an I/O error
        if e.errno in (errno.ENOSPC, errno.EIO, errno.EBADF, errno.EROFS, errno.EDQUOT):
            _drop_stdout()
        print(f"error: {e.filename or 'the output'}: {e.strerror or e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as e:  # a bug: one line for the user, the traceback on request
        if INTERRUPTED.is_set():  # the interrupt, turned into another error by C code it reached (import mujoco: ImportError)
            print("interrupted: nothing was written", file=sys.stderr)
            return EXIT_INTERRUPTED
        if os.environ.get("AGV_MJ_DEBUG"):
            raise
        print(
            f"error: internal error, a bug in agv-mj ({type(e).__name__}: {e}); please report it with the command "
            f"(AGV_MJ_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
