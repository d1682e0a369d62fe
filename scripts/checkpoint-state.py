#!/usr/bin/env python3
"""Whether two sablier checkpoints (format 6) hold the same state apart from their scene text.

The payload (after the 25-byte header: magic, version, law tag, length, CRC-32) is bincode: the run,
whose scene is a string (a u64 length, then the TOML text, which starts with `name = "`), and the
neighbour list's reach. Exit 0 when the payloads are equal once the scene strings are cut out and
the law tags agree; 1 otherwise. Prints the scene lines that differ.
   scripts/checkpoint-state.py OLD NEW
"""
import difflib
import struct
import sys


def split(path):
    data = open(path, "rb").read()
    tag, payload = data[12], data[25:]
    start = payload.find(b'name = "')
    if start < 8:
        sys.exit(f"{path}: no scene text found")
    length = struct.unpack("<Q", payload[start - 8:start])[0]
    return tag, payload[:start - 8] + payload[start + length:], payload[start:start + length].decode()


(tag_a, rest_a, text_a), (tag_b, rest_b, text_b) = split(sys.argv[1]), split(sys.argv[2])
for line in difflib.unified_diff(text_a.splitlines(), text_b.splitlines(), lineterm="", n=0):
    if not line.startswith(("---", "+++", "@@")):
        print("  scene:", line)
sys.exit(0 if tag_a == tag_b and rest_a == rest_b else 1)
