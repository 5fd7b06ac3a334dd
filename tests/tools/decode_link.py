#!/usr/bin/env python3
"""A short host-side decoder of the roomsense descriptor link (docs/interface.md, "The descriptor link").

usage: decode_link.py STREAM [--proto app/link/roomsense.proto]
Prints one JSON line per message, like `roomsense decode`. Needs python3-protobuf and protoc (the
.proto is compiled on the fly into a temporary directory).
"""
import argparse
import importlib
import json
import os
import subprocess
import sys
import tempfile
import zlib

from google.protobuf import json_format

TYPES = {1: "RoomDescriptor", 2: "Status"}


def cobs_decode(data):
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        i += 1
        if code == 0 or i + code - 1 > len(data):
            return None
        out += data[i:i + code - 1]
        i += code - 1
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def frames(stream):
    """Yields (type name, sequence, payload) or (None, reason, bytes) per frame."""
    for chunk in stream.split(b"\0")[:-1]:
        if not chunk:
            continue
        raw = cobs_decode(chunk)
        if raw is None or len(raw) < 10:
            yield None, "not valid COBS or too short", chunk
            continue
        body, crc = raw[:-4], int.from_bytes(raw[-4:], "little")
        if zlib.crc32(body) != crc:  # CRC-32/ISO-HDLC
            yield None, "CRC mismatch", chunk
            continue
        if body[0] != 1 or body[1] not in TYPES:
            yield None, "unknown version or type", chunk
            continue
        yield TYPES[body[1]], int.from_bytes(body[2:6], "little"), body[6:]


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser()
    p.add_argument("stream")
    p.add_argument("--proto", default=os.path.join(here, "..", "..", "app", "link", "roomsense.proto"))
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as out:
        proto_dir = os.path.dirname(os.path.abspath(args.proto))
        subprocess.run(["protoc", "-I", proto_dir, "--python_out", out, os.path.basename(args.proto)], check=True)
        sys.path.insert(0, out)
        pb = importlib.import_module("roomsense_pb2")
        with open(args.stream, "rb") as f:
            data = f.read()
        for index, (kind, seq, payload) in enumerate(frames(data)):
            if kind is None:
                print(json.dumps({"index": index, "damaged": True, "reason": seq}))
                continue
            msg = getattr(pb, kind)()
            msg.ParseFromString(payload)
            print(json.dumps({"index": index, "type": "roomsense.v1." + kind, "sequence": seq,
                              "message": json_format.MessageToDict(msg, preserving_proto_field_name=True)}))


if __name__ == "__main__":
    main()
