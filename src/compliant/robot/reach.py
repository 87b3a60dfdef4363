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
    reply: tuple[int, Callable[[bytes], bool]],
    timeout: float = CONNECT_SECONDS,
) -> None:
    """Refuse, in one line and within ``timeout`` s, a ``host`` where nothing listens on
    ``port`` (a refused connection is tried again until then: a robot or simulator
    starting up), or where what listens does not answer ``hello(sock)``, the first
    message of the robot's protocol, with the first ``reply[0]`` bytes of the robot's
    reply (``reply[1](data)`` says whether they are): silent, closing the connection, or
    answering something else (the libraries wait a minute or more on each)."""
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
    size, valid = reply
    data, problem = b"", ""
    with sock:
        try:
            sock.sendall(hello(sock))
            while len(data) < size:
                sock.settimeout(max(deadline - time.monotonic(), 0.5))
                chunk = sock.recv(size - len(data))
                if not chunk:
                    problem = "closes the connection without answering"
                    break
                data += chunk
        except TimeoutError:
            problem = f"sends no answer within {timeout:g} s"
        except OSError as exc:
            problem = f"drops the connection ({exc})"
    if not problem and not valid(data):
        problem = "answers, but not in the robot's protocol"
    if problem:
        raise ValueError(
            f"--host {host}: port {port} accepts a connection but {problem} to the robot's "
            "handshake (is it the robot's address?)"
        )
