#!/usr/bin/env python3
"""Tiles a scene k x k into one larger scene, scaling its spawners to a total agent count.

Each tile keeps its own walls, goals and plans; goals get field_bounds limited to their tile,
so navigation fields stay as small as in the original scene. Used to make the load-test scene
content/scenes/plaza_10k.json from plaza.json (the same construction as the simulation
benchmark's tiled plaza):

    content/tools/tile_scene.py content/scenes/plaza.json --tiles 3 --agents 10000 \
        --name plaza-10k > content/scenes/plaza_10k.json
"""
import argparse
import copy
import json
import math
import sys


def shift_point(p, dx, dy):
    return [round(p[0] + dx, 4), round(p[1] + dy, 4)]


def shift_rect(r, dx, dy):
    return {"min": shift_point(r["min"], dx, dy), "max": shift_point(r["max"], dx, dy)}


def shift_area(a, dx, dy):
    a = copy.deepcopy(a)
    if "rect" in a:
        a["rect"] = shift_rect(a["rect"], dx, dy)
    if "circle" in a:
        a["circle"]["center"] = shift_point(a["circle"]["center"], dx, dy)
    return a


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--tiles", type=int, required=True, help="k: the result has k x k tiles")
    ap.add_argument("--agents", type=int, required=True, help="total initial agents")
    ap.add_argument("--name", required=True)
    args = ap.parse_args()
    with open(args.scene) as f:
        tile = json.load(f)
    k = args.tiles
    (x0, y0), (x1, y1) = tile["bounds"]["min"], tile["bounds"]["max"]
    w, h = x1 - x0, y1 - y0
    per_tile = sum(sp["initial"] for sp in tile["spawners"])
    scale = args.agents / (per_tile * k * k)
    out = {key: copy.deepcopy(v) for key, v in tile.items()
           if key not in ("walls", "goals", "plans", "spawners")}
    out["name"] = args.name
    out["description"] = (f"{tile['name']} tiled {k} x {k} ({k * w:g} m x {k * h:g} m), "
                          f"{args.agents} agents; made by content/tools/tile_scene.py.")
    out["bounds"] = {"min": [x0, y0], "max": [x0 + k * w, y0 + k * h]}
    out["walls"], out["goals"], out["plans"], out["spawners"] = [], [], [], []
    placed = 0
    for ty in range(k):
        for tx in range(k):
            dx, dy = tx * w, ty * h
            suffix = f" {tx},{ty}"
            for wall in tile["walls"]:
                wall = copy.deepcopy(wall)
                wall["name"] = wall.get("name", "wall") + suffix
                if "polyline" in wall:
                    wall["polyline"] = [shift_point(p, dx, dy) for p in wall["polyline"]]
                if "rect" in wall:
                    wall["rect"] = shift_rect(wall["rect"], dx, dy)
                out["walls"].append(wall)
            for goal in tile["goals"]:
                goal = shift_area(goal, dx, dy)
                goal["name"] += suffix
                goal["field_bounds"] = {"min": [x0 + dx, y0 + dy], "max": [x1 + dx, y1 + dy]}
                out["goals"].append(goal)
            for plan in tile["plans"]:
                plan = copy.deepcopy(plan)
                plan["name"] += suffix
                plan["goals"] = [g + suffix for g in plan["goals"]]
                out["plans"].append(plan)
            for sp in tile["spawners"]:
                sp = copy.deepcopy(sp)
                sp["name"] += suffix
                sp["plan"] += suffix
                sp["area"] = shift_area(sp["area"], dx, dy)
                sp["initial"] = math.floor(sp["initial"] * scale)
                placed += sp["initial"]
                out["spawners"].append(sp)
    out["spawners"][-1]["initial"] += args.agents - placed
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
