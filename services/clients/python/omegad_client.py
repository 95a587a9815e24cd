"""A client for omegad, the angular-rate daemon, with nothing but the
standard library: connect to its Unix socket, ask for its status or the
latest estimate, or iterate over a live stream.

    import omegad_client
    with omegad_client.Client() as c:
        print(c.status()["sampling"]["measured_rate_hz"])
        for m in c.watch(rate_hz=10):
            print(m["omega"], m.get("sigma"))

Messages are the daemon's JSON objects as dicts (docs/protocol.md). A value
the daemon does not have is absent from the dict, never 0: use m.get(...).
"""

import json
import math
import os
import socket

__all__ = ["Client", "OmegadError", "ConnectError", "default_socket", "PROTOCOL"]

#: The protocol version this module is written against.
PROTOCOL = 1
#: A request line longer than this is refused by the daemon.
MAX_REQUEST_BYTES = 4096


def default_socket():
    """$OMEGAD_SOCKET, else the packaged daemon's socket."""
    return os.environ.get("OMEGAD_SOCKET") or "/run/omegad/omegad.sock"


class OmegadError(Exception):
    """The daemon answered with an ERROR, closed the connection, or said nothing in time."""


class ConnectError(OmegadError):
    """The socket could not be reached; the message says why and what to do."""


def _connect_error(path, error):
    if isinstance(error, FileNotFoundError):
        return ConnectError(
            "cannot connect to %s: no such file; is omegad running? systemctl status omegad"
            % path)
    if isinstance(error, ConnectionRefusedError):
        return ConnectError(
            "cannot connect to %s: connection refused; the socket is left over and omegad "
            "is not running: systemctl status omegad" % path)
    if isinstance(error, PermissionError):
        return ConnectError(
            "cannot connect to %s: permission denied; join the omegad group (sudo usermod "
            "-aG omegad $USER, then log in again)" % path)
    return ConnectError("cannot connect to %s: %s" % (path, error))


class Client:
    """One connection to omegad. `version` holds the daemon's VERSION greeting."""

    def __init__(self, path=None, timeout=5.0):
        self.path = path or default_socket()
        self.timeout = timeout
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.settimeout(timeout)
        try:
            self._sock.connect(self.path)
        except OSError as error:
            self._sock.close()
            raise _connect_error(self.path, error) from None
        self._buffer = b""
        self.version = self._read_class("VERSION")
        if self.version.get("proto") != PROTOCOL:
            # Newer fields are harmless; a different protocol version is not.
            raise OmegadError("omegad speaks protocol %s, this module %d"
                              % (self.version.get("proto"), PROTOCOL))

    def close(self):
        self._sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- requests -------------------------------------------------------

    def status(self):
        """The STATUS object: sensors, rates, faults, calibration, clients."""
        return self._request({"cmd": "status"}, "STATUS")

    def get(self):
        """The latest OMEGA. Raises OmegadError before the first estimate."""
        return self._request({"cmd": "get"}, "OMEGA")

    def watch(self, rate_hz=None, raw=False, count=None):
        """Yields OMEGA messages, `rate_hz` per second (None: every pair),
        until `count` have come or the caller stops iterating (which sends
        unwatch). A message after a loss carries "dropped": how many this
        client missed because it read too slowly."""
        request = {"cmd": "watch"}
        if rate_hz is not None:
            request["rate_hz"] = rate_hz
        if raw:
            request["raw"] = True
        self._request(request, "WATCH")
        received = 0
        try:
            while count is None or received < count:
                message = self._read()
                if message.get("class") == "OMEGA":
                    received += 1
                    yield message
                elif message.get("class") == "ERROR":
                    raise OmegadError(message.get("message", "ERROR"))
        finally:
            try:
                self._send({"cmd": "unwatch"})
            except OSError:
                pass

    # --- helpers --------------------------------------------------------

    @staticmethod
    def degrees(omega_radps):
        """rad/s to degrees per second."""
        return math.degrees(omega_radps)

    def _request(self, request, cls):
        self._send(request)
        return self._read_class(cls)

    def _send(self, request):
        line = json.dumps(request, separators=(",", ":")).encode() + b"\n"
        if len(line) > MAX_REQUEST_BYTES:
            raise ValueError("request longer than %d bytes" % MAX_REQUEST_BYTES)
        self._sock.sendall(line)

    def _read_class(self, cls):
        while True:
            message = self._read()
            got = message.get("class")
            if got == cls:
                return message
            if got == "ERROR":
                raise OmegadError("omegad: " + message.get("message", ""))
            # OMEGA of a running watch, or anything newer: not the reply.

    def _read(self):
        while b"\n" not in self._buffer:
            try:
                chunk = self._sock.recv(65536)
            except socket.timeout:
                raise OmegadError("no reply from omegad on %s within %.1f s"
                                  % (self.path, self.timeout)) from None
            if not chunk:
                raise OmegadError("omegad closed the connection on %s" % self.path)
            self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        return json.loads(line)
