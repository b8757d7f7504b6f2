#!/usr/bin/env python3
"""Generates apartment.json (the shipped 3-bedroom world). The JSON is what ships; this script only
keeps its geometry consistent (walls have a thickness of 0.1 m: each room's inner faces are separate
segments, so a picture hung in one room does not show through in the next one; door openings get
jambs). Run: python3 etc/worlds/make_apartment.py > etc/worlds/apartment.json

Plan (x east, y north, metres; 13 x 10 = 130 m2):
  south: living room [0, 6] x [0, 4.4], kitchen [6, 9.5], bathroom [9.5, 13]
  corridor [0, 13] x [4.4, 5.8]
  north: bedroom 1 [0, 4.5] x [5.8, 10], bedroom 2 [4.5, 8.5], bedroom 3 [8.5, 13]
Rich texture: living room, kitchen, bedroom 1. Poor: corridor and bedroom 2 (plain paint, one
small picture each), bathroom (plain tiles). Bedroom 3 is in between.
"""
import json
import math

T = 0.05  # half wall thickness
H = 2.5

ASPECT = {  # width / height of the opencv-doc photographs used
    "graf1.png": 800 / 640, "graf3.png": 800 / 640, "building.jpg": 868 / 600,
    "starry_night.jpg": 752 / 600, "fruits.jpg": 512 / 480, "HappyFish.jpg": 259 / 194,
    "baboon.jpg": 1.0, "messi5.jpg": 548 / 342, "aero1.jpg": 640 / 480, "aero3.jpg": 640 / 480,
    "leuvenA.jpg": 751 / 563, "board.jpg": 640 / 480, "home.jpg": 512 / 384, "orange.jpg": 1.0,
    "apple.jpg": 1.0, "butterfly.jpg": 493 / 356, "pic1.png": 400 / 300, "pic3.png": 400 / 300,
    "pic5.png": 400 / 300, "rubberwhale1.png": 584 / 388, "smarties.png": 413 / 356,
    "squirrel_cls.jpg": 535 / 426, "box_in_scene.png": 512 / 384, "Blender_Suzanne1.jpg": 640 / 480,
    "stuff.jpg": 640 / 480, "chicky_512.png": 1.0,
}

# Doors: (wall orientation, wall coordinate, lo, hi). "h": wall y = c, opening x in [lo, hi].
DOORS = [
    ("h", 4.4, 2.0, 3.3),    # living room - corridor
    ("h", 4.4, 7.0, 8.1),    # kitchen - corridor
    ("h", 4.4, 10.4, 11.4),  # bathroom - corridor
    ("v", 6.0, 1.0, 2.3),    # living room - kitchen (open passage)
    ("h", 5.8, 2.9, 4.0),    # corridor - bedroom 1
    ("h", 5.8, 5.4, 6.5),    # corridor - bedroom 2
    ("h", 5.8, 10.0, 11.1),  # corridor - bedroom 3
]


def plain(rgb):
    return {"procedural": "plain", "color": rgb}


def proc(kind, seed, rgb, **kw):
    d = {"procedural": kind, "seed": seed, "color": rgb}
    d.update(kw)
    return d


# Rooms: name, centre-line rectangle, base texture per face (S, E, N, W), pictures per face as
# (face, centre along the face's axis, picture height, image, bottom height).
ROOMS = [
    ("living", (0, 0, 6, 4.4),
     {"S": proc("stripes", 11, [190, 200, 215]), "E": plain([225, 215, 195]),
      "N": plain([225, 215, 195]), "W": proc("noise", 12, [215, 205, 185])},
     [("S", 1.0, 0.9, "graf1.png", 1.0), ("S", 4.6, 1.0, "starry_night.jpg", 1.0),
      ("W", 1.3, 0.9, "building.jpg", 1.1), ("N", 1.0, 0.7, "HappyFish.jpg", 1.2),
      ("N", 4.6, 0.8, "leuvenA.jpg", 1.1), ("E", 3.4, 0.8, "butterfly.jpg", 1.1)]),
    ("kitchen", (6, 0, 9.5, 4.4),
     {"S": proc("tiles", 21, [230, 230, 225], tile_m=1.2), "E": proc("tiles", 22, [230, 230, 225], tile_m=1.2),
      "N": plain([240, 230, 200]), "W": plain([240, 230, 200])},
     [("N", 6.6, 0.6, "fruits.jpg", 1.3), ("W", 3.4, 0.6, "orange.jpg", 1.3),
      ("E", 3.8, 0.55, "apple.jpg", 1.4), ("S", 8.3, 0.5, "smarties.png", 1.4)]),
    ("bathroom", (9.5, 0, 13, 4.4),
     {"S": proc("tiles", 31, [200, 220, 230], tile_m=0.9), "E": proc("tiles", 32, [200, 220, 230], tile_m=0.9),
      "N": plain([215, 230, 235]), "W": proc("tiles", 33, [200, 220, 230], tile_m=0.9)},
     []),
    ("corridor", (0, 4.4, 13, 5.8),
     {"S": plain([228, 226, 220]), "E": plain([228, 226, 220]), "N": plain([228, 226, 220]),
      "W": plain([228, 226, 220])},
     [("W", 5.1, 0.5, "pic3.png", 1.2)]),
    ("bedroom1", (0, 5.8, 4.5, 10),
     {"S": proc("noise", 41, [200, 210, 190]), "E": proc("stripes", 42, [210, 180, 170]),
      "N": proc("noise", 43, [200, 210, 190]), "W": plain([235, 225, 210])},
     [("N", 2.6, 0.8, "baboon.jpg", 1.2), ("W", 7.0, 0.7, "messi5.jpg", 1.2),
      ("E", 7.0, 0.7, "aero1.jpg", 1.1), ("S", 1.2, 0.7, "rubberwhale1.png", 1.2),
      ("W", 9.0, 0.5, "squirrel_cls.jpg", 1.4)]),
    ("bedroom2", (4.5, 5.8, 8.5, 10),
     {"S": plain([222, 224, 228]), "E": plain([222, 224, 228]), "N": plain([222, 224, 228]),
      "W": plain([222, 224, 228])},
     [("E", 7.8, 0.45, "pic5.png", 1.3)]),
    ("bedroom3", (8.5, 5.8, 13, 10),
     {"S": plain([230, 220, 205]), "E": proc("bricks", 61, [170, 90, 70]), "N": plain([230, 220, 205]),
      "W": plain([230, 220, 205])},
     [("N", 10.0, 0.7, "home.jpg", 1.2), ("W", 8.2, 0.6, "Blender_Suzanne1.jpg", 1.2)]),
]

BOXES = [  # centre, size, height, yaw, texture
    ((3.0, 0.5), (2.0, 0.85), 0.8, 0.0, proc("noise", 101, [90, 110, 150])),      # sofa
    ((3.0, 1.85), (1.0, 0.55), 0.42, 0.0, proc("wood", 102, [140, 95, 60])),       # coffee table
    ((0.35, 3.2), (0.5, 1.6), 1.9, 0.0, proc("stripes", 103, [150, 110, 80])),     # bookshelf
    ((4.7, 3.3), (1.3, 0.8), 0.75, 0.0, proc("wood", 104, [160, 120, 80])),        # dining table
    ((7.75, 0.4), (3.3, 0.6), 0.9, 0.0, proc("wood", 201, [200, 190, 170])),       # counter (south)
    ((9.1, 1.9), (0.6, 2.4), 0.9, 0.0, proc("wood", 202, [200, 190, 170])),        # counter (east)
    ((6.45, 3.9), (0.7, 0.7), 1.8, 0.0, proc("noise", 203, [235, 235, 235])),      # fridge
    ((12.05, 0.45), (1.7, 0.75), 0.55, 0.0, plain([245, 245, 245])),              # bathtub
    ((9.85, 2.6), (0.5, 0.8), 0.85, 0.0, proc("wood", 302, [120, 120, 120])),      # sink cabinet
    ((0.3, 5.1), (0.4, 0.8), 0.5, 0.0, proc("wood", 401, [100, 70, 50])),          # shoe rack
    ((0.9, 8.9), (1.6, 2.0), 0.5, 0.0, proc("noise", 501, [180, 60, 60])),         # bed 1
    ((4.15, 9.05), (0.6, 1.7), 2.0, 0.0, proc("wood", 502, [170, 130, 90])),       # wardrobe
    ((2.4, 9.7), (0.5, 0.4), 0.55, 0.0, proc("wood", 503, [120, 80, 50])),         # nightstand
    ((7.6, 9.0), (1.4, 1.9), 0.5, 0.0, plain([200, 200, 210])),                   # bed 2
    ((5.0, 9.7), (0.7, 0.4), 0.7, 0.0, plain([210, 210, 210])),                   # dresser
    ((12.15, 8.95), (1.6, 2.0), 0.5, 0.0, proc("stripes", 701, [60, 120, 160])),   # bed 3
    ((8.9, 7.1), (0.6, 1.2), 0.75, 0.0, proc("wood", 702, [150, 110, 70])),        # desk
    ((9.55, 7.1), (0.45, 0.45), 0.45, 0.4, proc("noise", 703, [40, 40, 40])),      # chair
]

ROUTE = [  # through every room and doorway; every leg keeps >= 0.3 m from walls and furniture
    (1.0, 2.2), (2.0, 3.4), (4.2, 2.45), (7.0, 1.65), (7.6, 2.9), (7.55, 5.1), (10.9, 5.1),
    (10.9, 3.0), (11.3, 1.8), (10.55, 6.9), (10.2, 8.6), (10.5, 5.15), (6.0, 5.15), (6.0, 7.0),
    (6.9, 7.6), (5.7, 5.2), (3.45, 5.15), (3.45, 6.9), (2.2, 7.6),
]


def face_segments(x0, y0, x1, y1):
    """Clockwise inner faces (interior on the right of from->to): S, E, N, W with their axis."""
    return {
        "S": ((x1, y0), (x0, y0), "x", -1, x1, y0),
        "E": ((x1, y1), (x1, y0), "y", -1, y1, x1),
        "N": ((x0, y1), (x1, y1), "x", +1, x0, y1),
        "W": ((x0, y0), (x0, y1), "y", +1, y0, x0),
    }


def main():
    walls = []
    for name, (cx0, cy0, cx1, cy1), bases, pictures in ROOMS:
        x0, y0, x1, y1 = cx0 + T, cy0 + T, cx1 - T, cy1 - T
        for face, (a, b, axis, sign, u0, fixed) in face_segments(x0, y0, x1, y1).items():
            lo, hi = sorted([a[0], b[0]] if axis == "x" else [a[1], b[1]])
            # Openings on this face: doors on the centre line within T of the face.
            cuts = []
            for o, c, dlo, dhi in DOORS:
                if (o == "h") == (axis == "x") and abs(c - fixed) <= T + 1e-9 and dlo < hi and dhi > lo:
                    cuts.append((max(dlo, lo), min(dhi, hi)))
            pieces, cur = [], lo
            for clo, chi in sorted(cuts):
                if clo > cur + 1e-9:
                    pieces.append((cur, clo))
                cur = chi
            if hi > cur + 1e-9:
                pieces.append((cur, hi))
            for plo, phi in pieces:
                start, end = (phi, plo) if sign < 0 else (plo, phi)
                pt = (lambda s: [round(s, 4), round(fixed, 4)]) if axis == "x" else (lambda s: [round(fixed, 4), round(s, 4)])
                wall = {"from": pt(start), "to": pt(end), "base": bases[face]}
                hung = []
                for f, centre, ph, img, z in pictures:
                    if f != face:
                        continue
                    pw = ph * ASPECT[img]
                    if not (plo <= centre - pw / 2 and centre + pw / 2 <= phi):
                        continue
                    u = (centre - pw / 2 - start) if sign > 0 else (start - (centre + pw / 2))
                    hung.append({"image": img, "width_m": round(pw, 3), "height_m": ph,
                                 "at": [round(u, 3), z]})
                if len(hung) == 1:
                    wall["texture"] = hung[0]
                elif hung:
                    wall["textures"] = hung
                walls.append(wall)
        for face, centre, ph, img, z in pictures:  # every picture must have found its wall
            pw = ph * ASPECT[img]
            assert any(img == t.get("image") for w in walls for t in ([w["texture"]] if "texture" in w else w.get("textures", []))), (name, img)
    for o, c, dlo, dhi in DOORS:  # jambs across the wall thickness
        for e in (dlo, dhi):
            a, b = ([e, c - T], [e, c + T]) if o == "h" else ([c - T, e], [c + T, e])
            walls.append({"from": a, "to": b, "base": plain([220, 220, 220])})

    boxes = [{"center": list(c), "size": list(s), "height": h, "yaw": yaw, "texture": t}
             for c, s, h, yaw, t in BOXES]
    world = {
        "name": "apartment-130",
        "x-generator": "etc/worlds/make_apartment.py",
        "wall_height": H,
        "floor": {"texture": proc("wood", 1, [175, 140, 100], tile_m=2.0)},
        "ceiling": {"texture": plain([238, 238, 235])},
        "texture_paths": ["/usr/share/doc/opencv-doc/examples/data"],
        "walls": walls,
        "boxes": boxes,
        "lights": {
            "day": {"gain": 1.0, "tint": [1.0, 1.0, 1.0]},
            "night": {"gain": 0.3, "tint": [1.0, 0.85, 0.65], "lamps": [
                {"at": [3.0, 2.4], "radius": 3.2, "gain": 2.2},
                {"at": [7.8, 2.4], "radius": 2.6, "gain": 2.0},
                {"at": [11.2, 2.2], "radius": 2.2, "gain": 1.8},
                {"at": [6.5, 5.1], "radius": 3.5, "gain": 1.2},
                {"at": [2.2, 7.9], "radius": 2.6, "gain": 2.0},
                {"at": [6.5, 7.9], "radius": 2.4, "gain": 1.4},
                {"at": [10.7, 7.9], "radius": 2.6, "gain": 1.8}]},
        },
        "people": {"count": 4, "radius": 0.22, "height": 1.75, "speed_mps": 0.7, "seed": 3},
        "start": [ROUTE[0][0], ROUTE[0][1], 0.0],
        "route": [list(p) for p in ROUTE],
    }
    print(json.dumps(world, indent=1))


if __name__ == "__main__":
    main()
