"""A small PNG reader and writer for the report's browser test (standard library only).

Reads the 8-bit, non-interlaced greyscale, RGB, palette and RGBA images that
Chromium's --screenshot writes; writes 8-bit RGB. Enough to look at a
screenshot's pixels, not a general PNG library.
"""
import struct
import zlib

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}


class Image:
    """width x height RGB pixels, rows of bytes (3 per pixel)."""

    def __init__(self, width, height, rows):
        self.width = width
        self.height = height
        self.rows = rows

    def pixel(self, x, y):
        r = self.rows[y]
        return r[3 * x], r[3 * x + 1], r[3 * x + 2]

    def crop(self, x0, y0, x1, y1):
        rows = [bytes(r[3 * x0:3 * x1]) for r in self.rows[y0:y1]]
        return Image(x1 - x0, y1 - y0, rows)


def _unfilter(data, width, height, bpp):
    stride = width * bpp
    rows = []
    prev = bytearray(stride)
    pos = 0
    for _ in range(height):
        kind = data[pos]
        line = bytearray(data[pos + 1:pos + 1 + stride])
        pos += 1 + stride
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 0xFF
            elif kind == 2:
                line[i] = (line[i] + b) & 0xFF
            elif kind == 3:
                line[i] = (line[i] + ((a + b) >> 1)) & 0xFF
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 0xFF
            elif kind != 0:
                raise ValueError("bad PNG filter type %d" % kind)
        rows.append(line)
        prev = line
    return rows


def read(path):
    with open(path, "rb") as f:
        blob = f.read()
    if not blob.startswith(_SIGNATURE):
        raise ValueError("%s is not a PNG file" % path)
    pos = len(_SIGNATURE)
    idat = b""
    palette = None
    width = height = depth = colour = interlace = None
    while pos < len(blob):
        (length,) = struct.unpack(">I", blob[pos:pos + 4])
        kind = blob[pos + 4:pos + 8]
        body = blob[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
        elif kind == b"PLTE":
            palette = body
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    if depth != 8 or interlace != 0 or colour not in _CHANNELS:
        raise ValueError("unsupported PNG: depth %s, colour type %s, interlace %s"
                         % (depth, colour, interlace))
    channels = _CHANNELS[colour]
    raw = _unfilter(zlib.decompress(idat), width, height, channels)
    rows = []
    for line in raw:
        if colour == 2:
            rows.append(bytes(line))
        elif colour == 6:
            out = bytearray(3 * width)
            out[0::3], out[1::3], out[2::3] = line[0::4], line[1::4], line[2::4]
            rows.append(bytes(out))
        elif colour == 0 or colour == 4:
            grey = line[0::channels]
            out = bytearray(3 * width)
            out[0::3] = out[1::3] = out[2::3] = grey
            rows.append(bytes(out))
        else:  # palette
            out = bytearray()
            for i in line:
                out += palette[3 * i:3 * i + 3]
            rows.append(bytes(out))
    return Image(width, height, rows)


def write(path, image):
    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))
    raw = b"".join(b"\x00" + r for r in image.rows)
    with open(path, "wb") as f:
        f.write(_SIGNATURE)
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", image.width, image.height, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(chunk(b"IEND", b""))


if __name__ == "__main__":
    import sys
    # png_image.py IN OUT x0 y0 x1 y1: crop (for looking at a part of a screenshot)
    img = read(sys.argv[1])
    x0, y0, x1, y1 = (int(v) for v in sys.argv[3:7])
    write(sys.argv[2], img.crop(x0, y0, min(x1, img.width), min(y1, img.height)))
