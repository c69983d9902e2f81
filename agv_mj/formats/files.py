"""Reading and writing files: TOML in and out, atomic writes, output checks made before any work.

Every file agv-mj writes goes through :func:`atomic_write`: the content is
written to a unique temporary file in the target folder and renamed into
place, so a reader sees the old file or the new one, never half of one; the
temporary file is removed on any failure or interrupt. :func:`check_output`
says, before a command starts its work, whether an output path can be
written at all (and is not one of the command's inputs).
"""

from __future__ import annotations

import os
import signal
import tempfile
import threading
import tomllib
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterable

from agv_mj.errors import Problem, SpecError


def read_toml(path: str | Path, *, what: str | None = None) -> dict:
    """Parse a TOML file; a missing, unreadable or malformed file raises :class:`SpecError`.

    ``what`` names where the path came from (``case.model``) in the message.
    """
    file = str(path)
    where = f" (named by {what})" if what else ""
    p = Path(path)
    if p.is_dir():
        raise SpecError([Problem(file, "", None, f"is a folder, not a file{where}")])
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError([Problem(file, "", None, f"file not found{where}")]) from None
    except UnicodeDecodeError as e:
        raise SpecError([Problem(file, "", None, f"is not UTF-8 text (byte {e.start}){where}")]) from None
    except OSError as e:
        raise SpecError([Problem(file, "", None, f"cannot be read: {e.strerror or e}{where}")]) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpecError([Problem(file, "", None, f"is not valid TOML: {e}")]) from None


def toml_text(doc: dict, header: str = "") -> str:
    """TOML of a document (tomli-w), with ``header`` as leading comment lines."""
    import tomli_w

    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    body = tomli_w.dumps(doc)
    return ("\n".join(lines) + "\n\n" if lines else "") + body


class OutputError(SpecError):
    """An output that cannot be written (a full disk, a file system that takes no new files): one line, like bad input."""


# The signals the CLI turns into an interrupt (agv_mj/cli/__init__.py) and that deferred_interrupts holds.
INTERRUPT_SIGNALS = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None)) if s is not None)


@contextmanager
def deferred_interrupts():
    """Hold SIGINT and SIGTERM over a few system calls that must run together (make a temporary file and take it over): one
    that comes meanwhile is delivered after them, to the handler that was in place. Outside the main thread, nothing is held
    (Python runs its signal handlers there only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: held.append(signum)) for s in INTERRUPT_SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if held:
            handler = previous[held[0]]
            if callable(handler):
                handler(held[0], None)
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), held[0])


def _new_temporary(path: Path, suffix: str, made: list) -> None:
    """Make a new empty file beside ``path`` (``.name.XXXX<suffix>``) and append it to ``made`` without an interrupt in
    between (the caller removes what ``made`` holds if anything fails, the held interrupt included)."""
    with deferred_interrupts():
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
        os.close(fd)
        made.append(Path(tmp))


@contextmanager
def _temporary_beside(path: Path):
    made: list[Path] = []  # the temporary file, once it exists: removed on any failure or interrupt from then on
    try:
        _new_temporary(path, ".part", made)
        yield made[0]
    except OSError as e:  # the place takes no new file, or the content could not be written (ENOSPC, EIO, ...)
        for p in made:
            p.unlink(missing_ok=True)
        what = "cannot be written" if made else "cannot be written there"
        raise OutputError([Problem(str(path), "", None, f"{what}: {e.strerror or e}")]) from None
    except BaseException:
        for p in made:
            p.unlink(missing_ok=True)
        raise


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` to fill a unique temporary file beside ``path``, then rename it into place.

    On any exception (KeyboardInterrupt included) the temporary file is
    removed and ``path`` is left as it was.
    """
    path = Path(path)
    with _temporary_beside(path) as tmp:
        write(tmp)
        os.chmod(tmp, 0o644 & ~_umask())
        os.replace(tmp, path)
    return path


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) atomically."""
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def check_output(path: str | Path | None, *, flag: str, suffixes: Iterable[str] = (), inputs: Iterable[str | Path] = ()) -> list[Problem]:
    """Problems that would stop ``path`` from being written: suffix, missing or unwritable folder, a folder in its place, an input."""
    if path is None:
        return []
    p = Path(path)
    file = str(p)
    suffixes = tuple(suffixes)
    if suffixes and p.suffix not in suffixes:
        return [Problem("command line", flag, file, "output suffix is not supported", choices=suffixes)]
    if p.is_dir():
        return [Problem("command line", flag, file, "is a folder; give a file name")]
    if p.exists() and not p.is_file():
        return [Problem("command line", flag, file, "is a special file (a device, a pipe or a socket); give a regular file's name")]
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        return [Problem("command line", flag, file, f"the folder {parent} does not exist")]
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        return [Problem("command line", flag, file, "cannot be written (permission denied)")]
    try:  # the place must take a new file (the temporary one beside it): /proc, a read-only mount, a full inode table do not
        with deferred_interrupts():  # (an interrupt between making and removing the probe would leave it)
            fd, probe = tempfile.mkstemp(dir=parent, prefix=f".{p.name}.", suffix=".probe")
            os.close(fd)
            os.unlink(probe)
    except OSError as e:
        return [Problem("command line", flag, file, f"cannot be written there: {e.strerror or e}")]
    for inp in inputs:
        try:
            if inp is not None and Path(inp).exists() and p.exists() and os.path.samefile(p, inp):
                return [Problem("command line", flag, file, f"is an input of this command ({inp}); it would be overwritten")]
        except OSError:
            continue
    return []


def require_outputs(*problems_lists: list[Problem]) -> None:
    """Raise one :class:`SpecError` with every output problem."""
    problems = [p for ps in problems_lists for p in ps]
    if problems:
        raise SpecError(problems)
