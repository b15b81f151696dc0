#!/usr/bin/env python3
"""A copy of a checkpoint with no surface anywhere: its occupancy's last bias pushed far
outside (and the checksum redone), for the tests of what a model without a surface does.
usage: empty_model.py MODEL.safetensors OUT.safetensors"""
import json
import struct
import sys
import zlib

data = bytearray(open(sys.argv[1], "rb").read())
n = struct.unpack("<Q", data[:8])[0]
meta = json.loads(data[8:8 + n])
last = max(int(k.split(".")[1]) for k in meta if k.startswith("occupancy.") and k.endswith(".bias"))
lo, hi = meta["occupancy.%d.bias" % last]["data_offsets"]
data[8 + n + lo:8 + n + hi] = struct.pack("<f", -1000.0) * ((hi - lo) // 4)
crc = 0
for lo, hi in sorted(tuple(t["data_offsets"]) for k, t in meta.items() if k != "__metadata__"):
    crc = zlib.crc32(bytes(data[8 + n + lo:8 + n + hi]), crc)
meta["__metadata__"]["crc32"] = "%08x" % crc
h = json.dumps(meta).encode()
h += b" " * ((8 - len(h) % 8) % 8)
open(sys.argv[2], "wb").write(struct.pack("<Q", len(h)) + h + bytes(data[8 + n:]))
