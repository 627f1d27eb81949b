"""Reads and writes the tensor files exchanged with the C++ tests.

A file is a sequence of records, all little-endian:
  u32 name length, name (UTF-8), u32 ndim, ndim x i64 dims, float64 values
  (row-major, product of dims; a scalar has ndim 0 and one value).
"""
import struct

import numpy as np


def read_tensors(path):
    out = {}
    with open(path, "rb") as f:
        data = f.read()
    pos = 0
    while pos < len(data):
        (name_len,) = struct.unpack_from("<I", data, pos)
        pos += 4
        name = data[pos:pos + name_len].decode()
        pos += name_len
        (ndim,) = struct.unpack_from("<I", data, pos)
        pos += 4
        dims = struct.unpack_from("<%dq" % ndim, data, pos)
        pos += 8 * ndim
        count = int(np.prod(dims)) if ndim else 1
        values = np.frombuffer(data, dtype="<f8", count=count, offset=pos).copy()
        pos += 8 * count
        out[name] = values.reshape(dims) if ndim else values[0]
    return out


def write_tensors(path, tensors):
    with open(path, "wb") as f:
        for name, value in tensors.items():
            a = np.ascontiguousarray(np.asarray(value, dtype="<f8"))
            raw = name.encode()
            f.write(struct.pack("<I", len(raw)))
            f.write(raw)
            f.write(struct.pack("<I", a.ndim))
            f.write(struct.pack("<%dq" % a.ndim, *a.shape))
            f.write(a.tobytes())
