"""Receives OSC datagrams with python-osc (a third-party decoder, not ours) on 127.0.0.1 and
prints each as a JSON line: a list of [address, [arguments...]], a bundle's messages in order.

    python osc_receive.py COUNT TIMEOUT_S

The first line printed is the port it listens on; it stops after COUNT datagrams, or when none
came for TIMEOUT_S seconds.
"""
import json
import socket
import sys

from pythonosc.osc_bundle import OscBundle
from pythonosc.osc_message import OscMessage


def messages(packet):
    if isinstance(packet, OscBundle):
        out = []
        for content in packet:
            out.extend(messages(content))
        return out
    return [[packet.address, list(packet.params)]]


def main():
    count, timeout_s = int(sys.argv[1]), float(sys.argv[2])
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(timeout_s)
    print(sock.getsockname()[1], flush=True)
    for _ in range(count):
        try:
            data = sock.recv(65536)
        except socket.timeout:
            break
        packet = OscBundle(data) if OscBundle.dgram_is_bundle(data) else OscMessage(data)
        print(json.dumps(messages(packet)), flush=True)


main()
