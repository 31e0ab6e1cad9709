#!/usr/bin/env python3
"""Decodes a PNG with nothing but Python's zlib and compares it to raw RGBA bytes.

    check_png.py FILE.png RAW.rgba WIDTH HEIGHT COLOUR_TYPE

An independent reader for the PNG writer's tests (libpng wrote the file; this is not libpng):
every chunk's CRC, the IHDR fields (8 bits, the expected colour type 2 = RGB or 6 = RGBA,
no interlace), the IDAT stream inflated and each row unfiltered (all five filter types), and
the pixels equal to RAW (RGBA, 4 bytes a pixel, top row first; for RGB, alpha must be 255
there). Exit 0 when they match; 1 with the first difference otherwise.
"""
import struct
import sys
import zlib


def fail(msg):
    print("check_png: " + msg)
    sys.exit(1)


def chunks(data):
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail("no PNG signature")
    pos = 8
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        if zlib.crc32(kind + body) & 0xFFFFFFFF != crc:
            fail("bad CRC in chunk " + kind.decode("latin-1"))
        yield kind, body
        pos += 12 + length


def paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def unfilter(raw, width, height, bpp):
    stride = width * bpp
    out = bytearray()
    prev = bytearray(stride)
    pos = 0
    for _ in range(height):
        kind = raw[pos]
        row = bytearray(raw[pos + 1:pos + 1 + stride])
        pos += 1 + stride
        for i in range(stride):
            a = row[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                row[i] = (row[i] + a) & 0xFF
            elif kind == 2:
                row[i] = (row[i] + b) & 0xFF
            elif kind == 3:
                row[i] = (row[i] + (a + b) // 2) & 0xFF
            elif kind == 4:
                row[i] = (row[i] + paeth(a, b, c)) & 0xFF
            elif kind != 0:
                fail("unknown filter type %d" % kind)
        out += row
        prev = row
    if pos != len(raw):
        fail("%d bytes after the last row" % (len(raw) - pos))
    return out


def main():
    png, raw_path, width, height, colour = sys.argv[1], sys.argv[2], *map(int, sys.argv[3:6])
    data = open(png, "rb").read()
    idat = b""
    ihdr = None
    kinds = []
    for kind, body in chunks(data):
        kinds.append(kind)
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
    if kinds[0] != b"IHDR" or kinds[-1] != b"IEND":
        fail("chunks out of order: %s" % kinds)
    w, h, depth, ctype, comp, filt, interlace = ihdr
    if (w, h) != (width, height):
        fail("size %dx%d, expected %dx%d" % (w, h, width, height))
    if depth != 8 or ctype != colour or comp != 0 or filt != 0 or interlace != 0:
        fail("IHDR depth %d colour type %d (expected 8, %d), compression %d, filter %d, interlace %d"
             % (depth, ctype, colour, comp, filt, interlace))
    bpp = {2: 3, 6: 4}[ctype]
    pixels = unfilter(zlib.decompress(idat), w, h, bpp)
    expected = open(raw_path, "rb").read()
    if len(expected) != w * h * 4:
        fail("raw file has %d bytes, expected %d" % (len(expected), w * h * 4))
    if bpp == 3:
        if any(expected[k] != 255 for k in range(3, len(expected), 4)):
            fail("written as RGB, but the image has alpha below 255")
        expected = bytes(b for k, b in enumerate(expected) if k % 4 != 3)
    if pixels != expected:
        k = next(i for i in range(len(expected)) if pixels[i] != expected[i])
        fail("pixel %d (x %d, y %d) differs: %d against %d"
             % (k // bpp, (k // bpp) % w, (k // bpp) // w, pixels[k], expected[k]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
