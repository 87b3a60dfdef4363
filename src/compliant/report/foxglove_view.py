"""A run on a Foxglove WebSocket server (``--view foxglove``): the ROS 2 topics of
:mod:`compliant.report.ros2_log`, CDR-encoded, from ``foxglove-sdk``'s server on
127.0.0.1 (extra ``view``).

- A simulated run (:func:`serve_run`) is served once computed: each client that
  subscribes to a topic is sent the whole of it, stamped with the run's time, until the
  command is stopped (Ctrl-C).
- A robot run (:class:`Stream`) is sent while it runs, as the Rerun stream is: the loop
  only appends its row, a thread of its own encodes every ``every`` rows and logs them to
  the clients subscribed then (a live view: a client sees from when it subscribes).
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..sim import Result
from .ros2_log import Encoders, ros2_messages
from .streaming import Batched

__all__ = ["HOST", "Stream", "serve_run"]

HOST = "127.0.0.1"
MAX_BACKLOG = 2_000_000  # messages queued per client at most (a simulated run sent whole)


class _Channels:
    """One foxglove channel per ROS 2 topic, with its message definition and encoder."""

    def __init__(self) -> None:
        self._encoders = Encoders()
        self.channels: dict[str, Any] = {}

    def encode(self, topic: str, kind: str, message: dict[str, Any]) -> bytes:
        """``message`` in CDR (:class:`compliant.report.ros2_log.Encoders`), its channel
        made on first use."""
        import foxglove

        if topic not in self.channels:
            text = self._encoders.definition(kind)
            schema = foxglove.Schema(name=kind, encoding="ros2msg", data=text.encode())
            self.channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="cdr")
        return self._encoders.encode(kind, message)

    def encoded(self, result: Result) -> dict[str, list[tuple[int, bytes]]]:
        """Each topic's messages of ``result``, encoded, with their times (ns)."""
        topics, _ = ros2_messages(result)
        return {
            topic: [(ns, self.encode(topic, kind, m)) for ns, m in messages]
            for topic, kind, messages in topics
            if messages
        }


def _start(port: int, backlog: int, listener: Any = None) -> Any:
    """The server on 127.0.0.1, queueing up to ``backlog`` messages per client (beyond,
    foxglove-sdk drops them)."""
    import foxglove

    return foxglove.start_server(
        name="compliant",
        host=HOST,
        port=port,
        server_listener=listener,
        message_backlog_size=backlog,
    )


def serve_run(result: Result, port: int, stop: threading.Event) -> Any:
    """Serve ``result`` on ``ws://127.0.0.1:port`` until ``stop`` (module docstring);
    returns the server once it listens (its ``port()``), for the caller to say."""
    channels = _Channels()
    messages = channels.encoded(result)
    requests: queue.Queue[tuple[int, str] | None] = queue.Queue()

    class Listener:
        def on_subscribe(self, client: Any, channel: Any) -> None:
            requests.put((client.id, channel.topic))

        def on_unsubscribe(self, client: Any, channel: Any) -> None:
            """Nothing to undo: a topic is sent whole at its subscription."""

    total = sum(len(m) for m in messages.values())
    server = _start(port, min(total + 1, MAX_BACKLOG), Listener())

    def send() -> None:
        while (request := requests.get()) is not None:
            client, topic = request
            chan = channels.channels[topic]
            for ns, data in messages.get(topic, []):
                chan.log(data, log_time=ns, sink_id=client)

    sender = threading.Thread(target=send, daemon=True)
    sender.start()

    def stopper() -> None:
        stop.wait()
        requests.put(None)
        sender.join(5.0)
        server.stop()

    threading.Thread(target=stopper, daemon=True).start()
    return server


class Stream(Batched):
    """A robot run sent to Foxglove's clients while it runs (module docstring), in
    batches of ``every`` rows (:class:`compliant.report.streaming.Batched`). ``port()``:
    where it listens."""

    def __init__(self, port: int, *, units: str, task_frame: Any, every: int = 100) -> None:
        self._meta = {"units": units, "task_frame": task_frame}
        self._channels = _Channels()
        self._server = _start(port, MAX_BACKLOG)
        self._static_sent = False
        super().__init__(every)

    def port(self) -> int:
        return int(self._server.port)

    def send(self, rows: list[dict[str, float]], faults: Sequence[dict[str, Any]] = ()) -> None:
        names = rows[0] if rows else {"t": 0.0}
        columns = {k: np.array([r.get(k, np.nan) for r in rows], dtype=float) for k in names}
        result = Result(columns, {**self._meta, "faults": list(faults)})
        for topic, messages in self._channels.encoded(result).items():
            if topic == "/tf_static":
                if self._static_sent:
                    continue
                self._static_sent = True
            chan = self._channels.channels[topic]
            for ns, data in messages:
                chan.log(data, log_time=ns)

    def finish(self, faults: Sequence[dict[str, Any]]) -> None:
        """The faults as diagnostics; the server stopped."""
        if faults:
            self.send([], faults)
        self._server.stop()
