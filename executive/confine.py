"""Where behavior files may be and point: the folders a behavior can make the executive read.

A behavior is data that may come from anyone who can write a file or send an LCM command, so
it must not be able to make the executive read (or quote in an error) any other file of the
host. Behavior files are read only inside these roots:

- the repository's `behaviors/` (its `stubs/` included),
- the states library, `$ROSCO_HOME/library/`,
- the folders listed in $ROSCO_BEHAVIOR_PATH (absolute, separated by os.pathsep), read by the
  executive when it starts a run and by `rosco run` before it sends one.

A path is resolved first (symbolic links followed) and then checked, so a link inside a root
that leads out is refused like the path it leads to. Files the executive writes have folders
of their own: speech goes to `$ROSCO_HOME/speech/`.
"""
from __future__ import annotations

import os
import re
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

from rosco.errors import UserError
from rosco.paths import rosco_home

ENV = "ROSCO_BEHAVIOR_PATH"
BEHAVIORS_DIR = Path(__file__).resolve().parents[1] / "behaviors"
STUBS_DIR = BEHAVIORS_DIR / "stubs"
# A library entry's name: a plain file name in the library folder (no folder, no `..`, no dot first).
ENTRY_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]{0,47}$")
LINK_OUT = "replace the link with the file itself (nothing was read or written)"

# The states of the files being included, outermost first: a refusal deep inside names the
# node's path in the hierarchy (situate/refine), not only its name in its own file.
_NESTING: ContextVar[tuple[str, ...]] = ContextVar("behavior_nesting", default=())


class OutsideRoots(UserError):
    """A path outside every folder it may be in; `reason` says so without saying where it was named."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)

    def at(self, where: str) -> UserError:
        """The same refusal, prefixed with where the path was named (file, state, field)."""
        return UserError(f"{where}: {self.reason}")


def library_dir() -> Path:
    """The states library: saved nodes, and the one-node behaviors `rosco library run` makes."""
    return rosco_home() / "library"


def library_entry(name: str) -> Path:
    """The file of the library entry `name` (an ENTRY_NAME), resolved: inside the library folder,
    else OutsideRoots (a link that leads out). Whether it exists is the caller's question."""
    return resolve_inside(library_dir() / f"{name}.yaml", [library_dir()], "library entries may be in",
                          remedy=LINK_OUT)


def library_entries() -> list[str]:
    """The names of the entries in the library folder, sorted."""
    return sorted(p.stem for p in library_dir().glob("*.yaml") if ENTRY_NAME.match(p.stem))


def speech_dir() -> Path:
    """The one folder speak writes WAV files into."""
    return rosco_home() / "speech"


def extra_roots() -> tuple[Path, ...]:
    """The folders of $ROSCO_BEHAVIOR_PATH; a relative one is refused (relative to what?)."""
    out = []
    for entry in os.environ.get(ENV, "").split(os.pathsep):
        if not entry.strip():
            continue
        folder = Path(entry).expanduser()
        if not folder.is_absolute():
            raise UserError(f"{ENV}: '{entry}' is not an absolute folder; list absolute folders separated "
                            f"by '{os.pathsep}', e.g. {ENV}={Path.home() / 'behaviors'}")
        out.append(folder)
    return tuple(out)


def roots() -> tuple[Path, ...]:
    """Every folder behavior files may be read from, resolved."""
    return tuple(dict.fromkeys(_resolve(p) for p in (BEHAVIORS_DIR, library_dir(), *extra_roots())))


def resolve_inside(path: Path | str, folders: Iterable[Path], what: str, written: str | None = None,
                   remedy: str | None = None) -> Path:
    """`path` with its links followed, if that is inside one of `folders`; else OutsideRoots.

    The refusal says "outside the folders {what}: ..." and then `remedy` (default: how to
    allow a folder for behaviors); `written` is the path as the person wrote it.
    Nothing is opened or tested for existence first: a refused path is never read."""
    allowed = tuple(dict.fromkeys(_resolve(f) for f in folders))
    lexical = Path(os.path.abspath(path))
    resolved = _resolve(lexical)
    if any(resolved.is_relative_to(folder) for folder in allowed):
        return resolved
    link = f" (a symbolic link to {resolved})" if resolved != lexical else ""
    named = (f"'{written}' is {lexical}{link}," if written is not None and written != str(lexical)
             else f"{lexical}{link} is")
    raise OutsideRoots(f"{named} outside the folders {what}: {', '.join(map(str, allowed))}; "
                       f"{remedy or _how_to_allow(resolved.parent)}")


def runnable(path: Path | str, written: str | None = None) -> Path:
    """A behavior file the executive may run: inside the roots (resolved), else OutsideRoots."""
    return resolve_inside(path, roots(), "the executive runs behavior files from", written)


def reference(path: Path | str, top: Path, written: str) -> Path:
    """A file a behavior names (a nested state_machine file): inside the roots or the folder of
    the top-level file being loaded. The executive runs only files inside the roots, so that
    folder widens nothing there; a person validating their own file keeps its neighbours."""
    return resolve_inside(path, (*roots(), _resolve(top).parent), "behavior files may reference", written)


def state_path(state: str) -> str:
    """The node's path in the hierarchy: the states that included this file, then `state`."""
    return "/".join((*_NESTING.get(), state))


@contextmanager
def nested_in(state: str) -> Iterator[None]:
    """While loading the file a state includes: its states' paths start with that state's."""
    token = _NESTING.set((*_NESTING.get(), state))
    try:
        yield
    finally:
        _NESTING.reset(token)


def _resolve(path: Path) -> Path:
    try:
        return Path(path).expanduser().resolve()
    except (OSError, RuntimeError, ValueError):   # a link loop, a NUL byte: nothing to open behind it
        return Path(os.path.abspath(path))


def _how_to_allow(folder: Path) -> str:
    listed = os.environ.get(ENV, "")
    value = f"{listed}{os.pathsep}{folder}" if listed else str(folder)
    return (f"move the file into one of them, or allow its folder: {ENV}={value} in the environment "
            "of the executive (`rosco launch`) and of `rosco run`")
