#!/usr/bin/env python3
"""Run SPlisHSPlasH (pip package pysplishsplash) on soak's canonical dam break.

Used by `soak bench` as the peer measured in the same run. Installs the package
with pip when it is missing, writes a SPlisHSPlasH scene with the same geometry
and particle spacing as soak's `dam_break`, runs it headless, and prints one
JSON object: the method, particles, steps, wall seconds, mean time step, the
surge front (T, Z) per exported frame (soak computes the errors from it with its
own reference tables), and how many particles left the tank.

Usage: splishsplash.py --method {wcsph,dfsph} --spacing 0.025 --until 0.5
"""
import argparse
import glob
import json
import os
import re
import struct
import subprocess
import sys
import tempfile
import time

PACKAGE = "pysplishsplash==2.19.0"
METHODS = {"wcsph": 0, "dfsph": 4}
COLUMN_WIDTH = 0.5
TANK = (2.0, 1.5, 0.5)


def ensure_installed():
    """Installs the wheel if needed. Importing it here would crash (see gl_preload)."""
    import importlib.util
    if importlib.util.find_spec("pySPlisHSPlasH") is None:
        subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", PACKAGE], check=True,
                       stdout=sys.stderr)


def gl_preload():
    """The wheel's libGLdispatch crashes beside the system libGLX: preload the system's copy."""
    try:
        out = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True).stdout
    except OSError:
        return None
    for line in out.splitlines():
        if "libGLdispatch.so.0" in line and "=>" in line:
            return line.split("=>")[1].strip()
    return None


def scene(method, spacing, unit_box):
    radius = spacing / 2.0
    config = {
        "particleRadius": radius,
        "simulationMethod": METHODS[method],
        "gravitation": [0, -9.81, 0],
        "enableVTKExport": True,
        "dataExportFPS": 200,
        "particleAttributes": "velocity",
        "boundaryHandlingMethod": 2,
    }
    if method == "wcsph":
        # Its velocity-only CFL explodes on this scene (VALIDATION.md): fixed dt.
        config.update({"cflMethod": 0, "timeStepSize": 1e-4})
        material = {"id": "Fluid", "density0": 1000, "stiffness": 50000, "exponent": 7,
                    "viscosityMethod": 1, "viscosity": 0.01}
    else:
        config.update({"cflMethod": 1, "cflFactor": 1, "cflMaxTimeStepSize": 0.005, "timeStepSize": 0.001,
                       "DFSPH": {"minIterations": 2, "maxIterations": 100, "maxError": 0.05,
                                 "maxIterationsV": 100, "maxErrorV": 0.1, "enableDivergenceSolver": True}})
        material = {"id": "Fluid", "density0": 1000, "viscosityMethod": 1, "viscosity": 0.01}
    return {
        "Configuration": config,
        "Materials": [material],
        "RigidBodies": [{
            "geometryFile": unit_box,
            "translation": [TANK[0] / 2, TANK[1] / 2, TANK[2] / 2],
            "scale": list(TANK),
            "isDynamic": False,
            "isWall": True,
            "mapInvert": True,
            "mapThickness": 0.0,
            "mapResolution": [40, 30, 15],
        }],
        "FluidBlocks": [{"denseMode": 0, "start": [0.0, 0.0, 0.0], "end": [0.5, 1.0, 0.5]}],
    }


def read_vtk_points(path):
    """Positions from a legacy binary VTK file (big-endian float32 POINTS)."""
    with open(path, "rb") as f:
        data = f.read()
    m = re.search(rb"POINTS (\d+) (\w+)\n", data)
    if not m:
        return []
    n = int(m.group(1))
    kind = m.group(2)
    size = 8 if kind == b"double" else 4
    start = m.end()
    fmt = ">" + ("d" if size == 8 else "f") * (3 * n)
    values = struct.unpack_from(fmt, data, start)
    return [values[3 * i:3 * i + 3] for i in range(n)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--method", choices=sorted(METHODS), required=True)
    ap.add_argument("--spacing", type=float, default=0.025)
    ap.add_argument("--until", type=float, default=0.5)
    args = ap.parse_args()

    ensure_installed()
    unit_box = os.path.join(os.path.dirname(sys.executable), "data", "models", "UnitBox.obj")
    if not os.path.exists(unit_box):
        found = glob.glob(os.path.join(sys.prefix, "**", "UnitBox.obj"), recursive=True)
        unit_box = found[0] if found else unit_box
    work = tempfile.mkdtemp(prefix=f"soak-peer-{args.method}-")
    scene_path = os.path.join(work, "scene.json")
    with open(scene_path, "w") as f:
        json.dump(scene(args.method, args.spacing, unit_box), f, indent=1)

    env = dict(os.environ)
    preload = gl_preload()
    if preload:
        env["LD_PRELOAD"] = preload
    splash = os.path.join(os.path.dirname(sys.executable), "splash")
    cmd = [splash if os.path.exists(splash) else "splash", "--no-gui", "--stopAt", str(args.until),
           "--output-dir", work, scene_path]
    start = time.time()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.time() - start
    log = proc.stdout + proc.stderr
    with open(os.path.join(work, "splash.log"), "w") as f:
        f.write(log)
    if proc.returncode != 0:
        print(json.dumps({"method": args.method, "error": f"splash exited {proc.returncode}", "log_tail": log[-2000:]}))
        return 1

    frames = sorted(glob.glob(os.path.join(work, "vtk", "*.vtk")),
                    key=lambda p: int(re.findall(r"(\d+)\.vtk$", p)[0]))
    time_scale = (2 * 9.81 / COLUMN_WIDTH) ** 0.5
    fps = 200.0
    front, particles, escaped = [], 0, 0
    for k, path in enumerate(frames):
        pts = read_vtk_points(path)
        if not pts:
            continue
        particles = len(pts)
        near_floor = [p[0] for p in pts if p[1] < 2 * args.spacing]
        z = (max(near_floor) if near_floor else 0.0) + args.spacing / 2
        front.append([k / fps * time_scale, z / COLUMN_WIDTH])
        if k == len(frames) - 1:
            d = args.spacing
            escaped = sum(1 for p in pts if p[0] < -d or p[0] > TANK[0] + d or p[1] < -d or p[2] < -d or p[2] > TANK[2] + d)

    # Its timing log: "Average time: SimStep: X ms", "Time sum: SimStep: Y ms",
    # "Average number: Time step size: dt". Steps = sum / average.
    def number(pattern):
        m = re.search(pattern, log)
        return float(m.group(1)) if m else None
    step_ms = number(r"Average time: SimStep:\s*([0-9.eE+-]+)\s*ms")
    sum_ms = number(r"Time sum: SimStep:\s*([0-9.eE+-]+)\s*ms")
    search_ms = number(r"Average time: neighborhood_search:\s*([0-9.eE+-]+)\s*ms")
    mean_dt = number(r"Average number: Time step size:\s*([0-9.eE+-]+)")
    steps = int(round(sum_ms / step_ms)) if step_ms and sum_ms else None
    print(json.dumps({
        "method": args.method,
        "particles": particles,
        "steps": steps,
        "wall_s": sum_ms / 1000.0 if sum_ms else wall,
        "process_wall_s": wall,
        "step_ms": step_ms,
        "neighbour_search_ms": search_ms,
        "mean_dt_s": mean_dt,
        "simulated_s": args.until,
        "front": front,
        "escaped": escaped,
        "work_dir": work,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
