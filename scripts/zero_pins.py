#!/usr/bin/env python3
"""Copies an ins checkpoint with both PINs set to the identity (the last layer of every
operation map zeroed, as at initialisation), to measure what the learned PINs do
(docs/RESULTS.md). Usage: zero_pins.py IN.safetensors OUT.safetensors"""
import json, struct, sys, zlib
import numpy as np

src, dst = sys.argv[1:3]
data = bytearray(open(src, "rb").read())
n = struct.unpack("<Q", data[:8])[0]
meta = json.loads(data[8:8 + n])
base = 8 + n
cfg = json.loads(meta["__metadata__"]["config"])
last = cfg["map_layers"]  # index of the last layer of each map
zeroed = 0
for name, t in meta.items():
    if name == "__metadata__" or name.startswith("adam_"):
        continue
    parts = name.split(".")
    if parts[0] in ("pin_c", "pin_d") and parts[2] in ("map_r", "map_t") and int(parts[3]) == last:
        lo, hi = t["data_offsets"]
        data[base + lo:base + hi] = bytes(hi - lo)
        zeroed += 1
# the CRC covers every tensor's bytes in file order
order = sorted((t["data_offsets"][0], t["data_offsets"][1]) for k, t in meta.items() if k != "__metadata__")
crc = 0
for lo, hi in order:
    crc = zlib.crc32(bytes(data[base + lo:base + hi]), crc)
meta["__metadata__"]["crc32"] = "%08x" % crc
header = json.dumps(meta).encode()
header += b" " * ((8 - len(header) % 8) % 8)
open(dst, "wb").write(struct.pack("<Q", len(header)) + header + bytes(data[base:]))
print("zeroed", zeroed, "tensors")
