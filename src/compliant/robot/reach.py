"""Refusing, within seconds, a robot host that does not answer.

Both client libraries hold the interpreter while they connect and wait for the robot's
first answer with their own timeouts: libfranka about 60 s on a host that accepts the
connection and never answers, ``ur_rtde`` longer. Before either connects, the host is
asked here for the first message of its protocol, with a deadline of a few seconds.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Callable

__all__ = ["CONNECT_SECONDS", "require_answer"]

CONNECT_SECONDS = 3.0  # s allowed for the robot to accept the connection and answer


def require_answer(
    host: str,
    port: int,
    hello: Callable[[socket.socket], bytes],
    timeout: float = CONNECT_SECONDS,
) -> None:
    """Refuse, in one line and within ``timeout`` s, a ``host`` where nothing listens on
    ``port`` (a refused connection is tried again until then: a robot or simulator
    starting up), or where what listens does not answer ``hello(sock)``, the first
    message of the robot's protocol. Any reply, or the host closing the connection, is
    an answer: what it means is the client library's to judge."""
    deadline = time.monotonic() + timeout
    while True:
        left = deadline - time.monotonic()
        try:
            sock = socket.create_connection((host, port), timeout=max(left, 0.1))
            break
        except OSError as exc:
            if time.monotonic() + 0.2 >= deadline:
                raise ValueError(
                    f"--host {host}: no robot answers on port {port} ({exc})"
                ) from None
            time.sleep(0.2)
    with sock:
        try:
            sock.sendall(hello(sock))
            sock.settimeout(max(deadline - time.monotonic(), 0.5))
            sock.recv(1)
        except TimeoutError:
            raise ValueError(
                f"--host {host}: port {port} accepts a connection but nothing answers the "
                f"robot's handshake within {timeout:g} s (is it the robot's address?)"
            ) from None
        except OSError:  # reset by the host: an answer
            pass
