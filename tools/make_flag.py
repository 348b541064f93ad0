"""Draws drape's flag texture (assets/flag.png): a deep blue field, a gold band along the
hoist, a white wave across the fly and a gold star-like emblem. Pure Python, no deps."""
import math, struct, zlib, sys

W, H = 512, 512
BLUE = (22, 58, 128)
NAVY = (12, 34, 84)
GOLD = (240, 184, 48)
WHITE = (246, 244, 236)
RED = (200, 48, 52)

def mix(a, b, t):
    return tuple(int(round(x + (y - x) * t)) for x, y in zip(a, b))

def pixel(x, y):
    u, v = (x + 0.5) / W, (y + 0.5) / H
    c = mix(BLUE, NAVY, v * 0.6)
    # Hoist band.
    if u < 0.12:
        c = GOLD if u > 0.02 else mix(GOLD, NAVY, 0.35)
    # White wave across the fly, with a red core.
    w = 0.5 + 0.12 * math.sin((u - 0.12) * 2.0 * math.pi * 1.3)
    d = abs(v - w)
    if u >= 0.12:
        if d < 0.085:
            c = WHITE
        if d < 0.03:
            c = RED
    # Emblem: an eight-pointed star in the upper hoist quarter.
    cx, cy = 0.32, 0.22
    dx, dy = u - cx, v - cy
    r = math.hypot(dx, dy)
    a = math.atan2(dy, dx)
    star = 0.085 + 0.04 * math.cos(8 * a)
    if r < star:
        c = GOLD
    if r < 0.035:
        c = WHITE
    # Thin weave texture so the cloth reads as fabric up close.
    weave = 0.04 * ((x % 4 < 2) ^ (y % 4 < 2))
    return mix(c, (0, 0, 0), weave)

rows = []
for y in range(H):
    row = bytearray([0])
    for x in range(W):
        row.extend(pixel(x, y))
    rows.append(bytes(row))
raw = b"".join(rows)

def chunk(tag, data):
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
open(sys.argv[1] if len(sys.argv) > 1 else "assets/flag.png", "wb").write(png)
