"""What the interop scripts share: a check that stops the script on the first failure, and a
free loopback port."""

import socket
import sys


def check(condition, message):
    """Prints `ok: message`, or `FAIL: message` and exits 1."""
    if not condition:
        print(f"FAIL: {message}", file=sys.stderr)
        sys.exit(1)
    print(f"ok: {message}")


def free_port():
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
