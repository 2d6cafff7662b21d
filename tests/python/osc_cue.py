"""Sends OSC cues with python-osc (a third-party encoder, as QLab or TouchOSC would be) from one
UDP socket on 127.0.0.1, and reads each reply with python-osc's decoder.

    python osc_cue.py PORT

Each line on stdin is a JSON [address, [arguments...]] (ints, floats, strings, booleans); for
each, one JSON line is printed: {"address": reply address, "args": [...]}, or {"timeout": true}
when no reply came within two seconds.
"""
import json
import socket
import sys

from pythonosc.osc_message import OscMessage
from pythonosc.osc_message_builder import OscMessageBuilder


def main():
    port = int(sys.argv[1])
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    for line in sys.stdin:
        address, args = json.loads(line)
        builder = OscMessageBuilder(address=address)
        for arg in args:
            builder.add_arg(arg)
        sock.sendto(builder.build().dgram, ("127.0.0.1", port))
        try:
            data, _ = sock.recvfrom(65536)
            reply = OscMessage(data)
            print(json.dumps({"address": reply.address, "args": list(reply.params)}), flush=True)
        except (socket.timeout, ConnectionRefusedError):
            print(json.dumps({"timeout": True}), flush=True)


if __name__ == "__main__":
    main()
