#!/usr/bin/env python3
"""Writes a minimal valid single-frame MR DICOM (4x4 pixels, explicit VR little endian) with the
tags read_dicom_series uses: the seed of the DICOM fuzz target. Usage: make_dicom_seed.py OUT."""
import struct
import sys


def element(group, elem, vr, value):
    if isinstance(value, str):
        value = value.encode()
        if len(value) % 2:
            value += b" " if vr != "UI" else b"\0"
    head = struct.pack("<HH", group, elem) + vr.encode()
    if vr in ("OB", "OW", "UN", "SQ", "UT"):
        return head + b"\0\0" + struct.pack("<I", len(value)) + value
    return head + struct.pack("<H", len(value)) + value


def main(out):
    syntax = "1.2.840.10008.1.2.1"
    meta_body = (element(0x0002, 0x0001, "OB", b"\0\1")
                 + element(0x0002, 0x0002, "UI", "1.2.840.10008.5.1.4.1.1.4")
                 + element(0x0002, 0x0003, "UI", "1.2.3.4.5.6.7")
                 + element(0x0002, 0x0010, "UI", syntax))
    meta = element(0x0002, 0x0000, "UL", struct.pack("<I", len(meta_body))) + meta_body
    pixels = struct.pack("<16H", *range(0, 160, 10))
    ds = (element(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.4")
          + element(0x0008, 0x0018, "UI", "1.2.3.4.5.6.7")
          + element(0x0008, 0x0060, "CS", "MR")
          + element(0x0018, 0x1060, "DS", "0")
          + element(0x0020, 0x000E, "UI", "1.2.3.4.5")
          + element(0x0020, 0x0032, "DS", "-10\\-20\\30")
          + element(0x0020, 0x0037, "DS", "1\\0\\0\\0\\1\\0")
          + element(0x0028, 0x0002, "US", struct.pack("<H", 1))
          + element(0x0028, 0x0004, "CS", "MONOCHROME2")
          + element(0x0028, 0x0010, "US", struct.pack("<H", 4))
          + element(0x0028, 0x0011, "US", struct.pack("<H", 4))
          + element(0x0028, 0x0030, "DS", "1.5\\1.5")
          + element(0x0028, 0x0100, "US", struct.pack("<H", 16))
          + element(0x0028, 0x0101, "US", struct.pack("<H", 12))
          + element(0x0028, 0x0102, "US", struct.pack("<H", 11))
          + element(0x0028, 0x0103, "US", struct.pack("<H", 0))
          + element(0x0028, 0x1052, "DS", "0")
          + element(0x0028, 0x1053, "DS", "1")
          + element(0x7FE0, 0x0010, "OW", pixels))
    with open(out, "wb") as f:
        f.write(b"\0" * 128 + b"DICM" + meta + ds)


if __name__ == "__main__":
    main(sys.argv[1])
