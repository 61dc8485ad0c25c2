#!/usr/bin/env python3
"""Writes the example scenes of examples/scenes/ (run from anywhere; no dependencies).

city.geojson   a Manhattan-like block city over 400 x 400 m: 10 x 10 blocks of 28 m on a 40 m
               pitch (12 m streets), roofs 12 to 90 m, a 120 m tower block, a tower mast on
               the north-west roof, a no-fly zone (a hospital's helipad corridor), and the 25
               clusters at the street crossings of the sub-region centres.
corridor.geojson  a no-fly wall over x in [160, 240], y in [0, 320]: on the default 5 x 5 grid
               (80 m cells) rows 0 to 3 of column 2 are closed, row 4 open; from A = (0, 0)
               to B = (4, 0) the shortest flight is 12 moves (4 north, 4 east, 4 south;
               Manhattan: 4).
mask.png       a 16 x 16 uavSim mask (one pixel per cell, 25 m cells over 400 m): red no-fly
               band, yellow buildings, green low buildings flown over, blue landing corners.
"""
import json, os, struct, zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def rect(x0, y0, x1, y1):
    return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]


def feature(kind, geometry, **props):
    return {"type": "Feature", "properties": {"kind": kind, **props}, "geometry": geometry}


def poly(kind, ring, **props):
    return feature(kind, {"type": "Polygon", "coordinates": ring}, **props)


def point(kind, x, y, **props):
    return feature(kind, {"type": "Point", "coordinates": [x, y]}, **props)


def write(name, features):
    with open(os.path.join(HERE, name), "w") as f:
        json.dump({"type": "FeatureCollection", "features": features}, f, indent=1)
        f.write("\n")


def city():
    feats = []
    seed = 20240
    for i in range(10):
        for j in range(10):
            seed = (seed * 1103515245 + 12345) % 2**31
            h = 12 + (seed >> 8) % 79  # 12 .. 90 m
            if (i, j) == (6, 6):
                h = 120  # the tower block
            x, y = 40 * i + 6, 40 * j + 6
            feats.append(poly("building", rect(x, y, x + 28, y + 28), height_m=h, name=f"block {i},{j}"))
    # The tower's roof: block (0, 9) is 40 m high; the mast stands 15 m above it.
    feats[9]["properties"]["height_m"] = 40
    feats.append(point("tower", 20, 380, height_m=55))
    # A no-fly zone over the hospital blocks (x in [160, 240], y in [80, 320]).
    feats.append(poly("no-fly", rect(160, 80, 240, 320), name="hospital helipad"))
    for i in range(5):
        for j in range(5):
            feats.append(point("cluster", 40 + 80 * i, 40 + 80 * j))
    write("city.geojson", feats)


def corridor():
    write("corridor.geojson", [poly("no-fly", rect(160, 0, 240, 320), name="wall, open at the north row")])


def png(name, pixels):
    h, w = len(pixels), len(pixels[0])
    raw = b"".join(b"\x00" + bytes(c for px in row for c in px) for row in pixels)
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    data += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data)


def mask():
    W, R, Y, G, B = (255, 255, 255), (255, 0, 0), (255, 255, 0), (0, 255, 0), (0, 0, 255)
    n = 16
    px = [[W] * n for _ in range(n)]  # px[row][col], row 0 = north
    for row in range(2, 14):
        px[row][7] = R  # a no-fly band down the middle, open at rows 0-1 and 14-15
        px[row][8] = R
    for (r0, c0) in [(3, 2), (9, 3), (4, 11), (10, 12)]:
        for dr in range(2):
            for dc in range(2):
                px[r0 + dr][c0 + dc] = Y
    for (r, c) in [(6, 4), (7, 4), (12, 10), (2, 13)]:
        px[r][c] = G
    px[n - 1][0] = B  # A at cell (0, 0) (the south-west corner is the last row)
    px[0][n - 1] = B  # B at cell (15, 15)
    png("mask.png", px)


if __name__ == "__main__":
    city()
    corridor()
    mask()
