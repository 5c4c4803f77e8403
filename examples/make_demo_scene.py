#!/usr/bin/python3
"""Writes demo_scene.json: 240 particles (20-75 um radius) on a jittered lattice above a floor,
periodic in y, and a blade (box) that sweeps through the settled pile. Deterministic (seed 7)."""
import json
import random

random.seed(7)
L, W = 1.2e-3, 0.6e-3
particles = []
spacing = 160e-6
for k in range(4):
    for j in range(3):
        for i in range(20):
            r = random.uniform(20e-6, 75e-6)
            particles.append({
                "radius": f"{r * 1e6:.3f} um",
                "species": "fine" if r < 30e-6 else "coarse",
                "position": [f"{(0.15e-3 + (i % 5) * spacing + random.uniform(-5e-6, 5e-6)) * 1e6:.3f} um",
                             f"{(0.1e-3 + j * spacing + (i // 5) * 0.25 * spacing) * 1e6 % (W * 1e6):.3f} um",
                             f"{(0.1e-3 + (4 * k + i // 5) * spacing) * 1e6:.3f} um"],
            })
case = {
    "case_type": "scene",
    "name": "demo: a small polydisperse pile settles and a blade sweeps it",
    "seed": 7,
    "materials": {"steel": {}},
    "species": [{"name": "coarse", "material": "steel"}, {"name": "fine", "material": "steel"}],
    "domain": {"lo": [0, 0, 0], "hi": [f"{L * 1e6:.0f} um", f"{W * 1e6:.0f} um", "3000 um"],
               "periodic": [False, True, False]},
    "duration": "40 ms",
    "output": {"interval": "4 ms"},
    "walls": [
        {"name": "bed", "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]},
        {"name": "back", "type": "plane", "point": [0, 0, 0], "normal": [1, 0, 0], "adhesion": False},
        {"name": "blade", "type": "box", "center": ["-100 um", "300 um", "1500 um"],
         "half_extents": ["50 um", "400 um", "1350 um"],
         "motion": {"velocity": ["25 mm/s", 0, 0], "start": "15 ms"}},
    ],
    "particles": particles,
}
with open("demo_scene.json", "w") as f:
    json.dump(case, f, indent=1)
print(f"demo_scene.json: {len(particles)} particles")
