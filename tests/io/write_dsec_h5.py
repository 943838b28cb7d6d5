#!/usr/bin/python3
"""Writes DSEC-layout event files with h5py (Debian's python3-h5py over libhdf5): an independent
writer, so the C++ DsecEventReader is not tested only against DsecEventWriter.

The layout is DSEC's (dsec.ifi.uzh.ch/data-format): /events/{p,t,x,y}, /ms_to_idx, /t_offset,
t in microseconds relative to /t_offset, ms_to_idx[ms] = first index with t >= 1000 ms.
VECtor distributes its <seq>.synced.{left,right}_event.hdf5 "in DSEC format" (its download
page); the scripts that read them in the wild index /t_offset with [:], i.e. a 1-element array
rather than DSEC's scalar, so --offset-shape covers both.

usage: write_dsec_h5.py OUT.h5 --camera C [--events N] [--compression none|gzip|blosc]
                        [--t-dtype uint32|int64] [--offset-shape scalar|array]

Content (tests/io/test_dsec_h5.cpp and tests/convert/test_convert.cpp assert numbers derived
from these formulas):
  event k (0-based) of camera C: absolute time T0 + 10 us * k + 3 us * C,
    x = (7 k + C) % 640, y = (3 k) % 480, p = 1 if k % 3 == 0 else 0;
  /t_offset = T0 + C - 1000 us (so t of the first event is 1000 + 2 C us: not zero);
  T0 = 1500000000123456 us, the clock of tests/io/write_test_bag.py (its ns truncated), so the
  bag's IMU and these events share one clock, as VECtor's streams do.
  blosc = HDF5 filter 32001 with the ZSTD codec, level 5, byte shuffle: what DSEC uses.
"""
import argparse

import h5py
import numpy as np

T0_US = 1500000000123456


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--camera", type=int, required=True)
    ap.add_argument("--events", type=int, default=20000)
    ap.add_argument("--compression", choices=["none", "gzip", "blosc"], default="none")
    ap.add_argument("--t-dtype", choices=["uint32", "int64"], default="uint32")
    ap.add_argument("--offset-shape", choices=["scalar", "array"], default="scalar")
    a = ap.parse_args()

    c = a.camera
    k = np.arange(a.events, dtype=np.int64)
    t_abs = T0_US + 10 * k + 3 * c
    t_offset = T0_US + c - 1000
    t_rel = t_abs - t_offset
    x = ((7 * k + c) % 640).astype("<u2")
    y = ((3 * k) % 480).astype("<u2")
    p = (k % 3 == 0).astype("u1")
    last_ms = int(t_rel[-1] // 1000) if a.events else -1
    ms_to_idx = np.searchsorted(t_rel, np.arange(last_ms + 1, dtype=np.int64) * 1000, side="left")

    kw = {}
    if a.compression == "gzip":
        kw = dict(compression="gzip", compression_opts=4, chunks=(4096,))
    elif a.compression == "blosc":
        # Blosc's cd_values: 4 slots the filter fills in, then level, shuffle, codec (5 = ZSTD).
        kw = dict(compression=32001, compression_opts=(0, 0, 0, 0, 5, 1, 5), chunks=(4096,))
    if a.events == 0:
        kw = {}

    with h5py.File(a.out, "w") as f:
        g = f.create_group("events")
        g.create_dataset("p", data=p, **kw)
        g.create_dataset("t", data=t_rel.astype("<u4" if a.t_dtype == "uint32" else "<i8"), **kw)
        g.create_dataset("x", data=x, **kw)
        g.create_dataset("y", data=y, **kw)
        f.create_dataset("ms_to_idx", data=ms_to_idx.astype("<u8"))
        if a.offset_shape == "scalar":
            f.create_dataset("t_offset", data=np.int64(t_offset))
        else:
            f.create_dataset("t_offset", data=np.array([t_offset], dtype="<i8"))


if __name__ == "__main__":
    main()
