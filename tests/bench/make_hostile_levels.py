#!/usr/bin/env python3
"""Writes the hostile levels of README "Trust under load" into OUT/levels:
paths.gltf (absolute, '..', a symlink out, a device link, a directory, two good volumes),
many.gltf (10,000 volume nodes), chain.gltf (100,000 nested nodes), huge.gltf (a volume
scaled x1000 beside a small one). Time each with
  /usr/bin/time -f "%e s, %M KB" build/bin/sample_host --level OUT/levels/NAME.gltf --no-generate \
      --screenshot /tmp/x.png --width 64 --height 64
Usage: make_hostile_levels.py OUT BUNDLE (e.g. /tmp/hostile out/plant.exgb)"""
import json, os, shutil, sys

out, bundle = sys.argv[1], os.path.abspath(sys.argv[2])
levels = os.path.join(out, "levels")
os.makedirs(os.path.join(levels, "dir.exgb"), exist_ok=True)
shutil.copy(bundle, os.path.join(levels, "plant.exgb"))
for name, target in [("escape.exgb", bundle), ("device.exgb", "/dev/zero")]:
    p = os.path.join(levels, name)
    if os.path.lexists(p):
        os.remove(p)
    os.symlink(target, p)

def level(nodes, roots=None):
    return {"asset": {"version": "2.0"}, "scene": 0,
            "scenes": [{"nodes": roots if roots is not None else list(range(len(nodes)))}], "nodes": nodes}

def vol(name, path, t=(0, 0, 0), s=(0.3, 0.3, 0.3), seed=1):
    return {"name": name, "translation": list(t), "scale": list(s),
            "extras": {"excellgen": {"bundle": path, "seed": seed, "volume": "box"}}}

def write(name, data):
    with open(os.path.join(levels, name), "w") as f:
        json.dump(data, f)

write("paths.gltf", level([vol("good_a", "plant.exgb"), vol("absolute", bundle, (1, 0, 0)),
                           vol("climb", "../.." + bundle, (2, 0, 0)), vol("escape_link", "escape.exgb", (3, 0, 0)),
                           vol("device", "device.exgb", (4, 0, 0)), vol("directory", "dir.exgb", (5, 0, 0)),
                           vol("good_b", "plant.exgb", (6, 0, 0), seed=2)]))
write("many.gltf", level([vol("v%d" % i, "plant.exgb", (i % 100, 0, i // 100), (0.2, 0.2, 0.2), i) for i in range(10000)]))
write("chain.gltf", level([{"name": "n%d" % i, "children": [i + 1]} for i in range(99999)] + [vol("deep", "plant.exgb")], [0]))
write("huge.gltf", level([vol("huge", "plant.exgb", s=(1000, 1000, 1000)), vol("small", "plant.exgb", (3000, 0, 0))]))
print("wrote", ", ".join(sorted(f for f in os.listdir(levels) if f.endswith(".gltf"))), "in", levels)
