"""Interrupts that are never lost: Ctrl-C (SIGINT) and SIGTERM while cablelift works.

Inside :func:`handled`, SIGINT raises :class:`KeyboardInterrupt` and SIGTERM raises
:class:`Terminated` (a ``KeyboardInterrupt`` too, so every clean-up written for Ctrl-C runs
for it), and each is remembered: a library that catches the exception on its way out
(plotting and recording libraries run user callbacks and may) cannot make it vanish, because
:func:`check` raises it again wherever cablelift looks next, and :func:`received` still tells
the command line that the run was interrupted. Native flights look at Python's signals every
0.2 simulated seconds, so an interrupt stops them too.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

__all__ = ["Terminated", "check", "exit_status", "handled", "received"]


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: the process is asked to stop, as Ctrl-C asks it."""


_received: list[int] = []


def _handler(signum: int, _frame: FrameType | None) -> None:
    _received.append(signum)
    if signum == signal.SIGTERM:
        raise Terminated()
    raise KeyboardInterrupt()


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """Installs the handlers for the block (main thread only; elsewhere it does nothing) and
    restores the previous ones after it, forgetting what it received."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    _received.clear()
    for s in previous:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        # What was received belongs to this block: later work outside it is not interrupted.
        _received.clear()


def received() -> int | None:
    """The first signal received inside :func:`handled`, or ``None``."""
    return _received[0] if _received else None


def check() -> None:
    """Raises the interrupt again when one was received and then swallowed by someone."""
    first = received()
    if first is not None:
        raise Terminated() if first == signal.SIGTERM else KeyboardInterrupt()


def exit_status(signum: int | None) -> int:
    """The shell's exit status for a process stopped by ``signum``: 128 + its number (130
    for SIGINT, 143 for SIGTERM)."""
    return 128 + int(signum if signum is not None else signal.SIGINT)
