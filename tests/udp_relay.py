"""A small loopback UDP relay that drops datagrams, seeded: a lossy link between two real peers."""

from __future__ import annotations

import random
import select
import socket
import threading


class LossyRelay:
    """Listens on 127.0.0.1:``port``; forwards to 127.0.0.1:``server_port`` and back, dropping each
    datagram with probability ``loss`` in each direction."""

    def __init__(self, server_port: int, loss: float, seed: int = 0) -> None:
        self.server = ("127.0.0.1", server_port)
        self.loss = loss
        self.rng = random.Random(seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.client: tuple[str, int] | None = None
        self.dropped = self.passed = 0
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> LossyRelay:
        self._t.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._t.join(2.0)
        self.front.close()
        self.back.close()

    def _pass(self) -> bool:
        keep = self.rng.random() >= self.loss
        self.passed += keep
        self.dropped += not keep
        return keep

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for s in ready:
                data, addr = s.recvfrom(65535)
                if s is self.front:
                    self.client = addr
                    if self._pass():
                        self.back.sendto(data, self.server)
                elif self.client is not None and self._pass():
                    self.front.sendto(data, self.client)
