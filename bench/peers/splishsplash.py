#!/usr/bin/env python3
"""Run SPlisHSPlasH (pip package pysplishsplash) on soak's canonical dam break.

Used by `soak bench` as the peer measured in the same run. Installs the package
with pip when it is missing, writes a SPlisHSPlasH scene with the same geometry,
particle spacing and particle positions as soak's `dam_break` (a 20 x 40 x 20
block at 0.025 m), runs it headless through its Python API, and prints one JSON
object: the method, particles, steps, wall seconds of its own steps, mean time
step, the surge front (T, Z) after every step at the simulated time its time
manager reports (soak computes the errors from it with its own reference
tables), and how many particles left the tank.

Usage: splishsplash.py --method {wcsph,dfsph} --spacing 0.025 --until 0.5
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys
import tempfile
import time

PACKAGES = ["pysplishsplash==2.19.0", "numpy"]
METHODS = {"wcsph": 0, "dfsph": 4}
COLUMN_WIDTH = 0.5
TANK = (2.0, 1.5, 0.5)


def tank(spacing):
    """SPlisHSPlasH keeps its particles a diameter from its walls, soak half a
    spacing: its tank is one spacing deeper (z) so the same 20 particles fit
    across it (in x and y the column's far faces are free)."""
    return (TANK[0], TANK[1], TANK[2] + spacing)


def ensure_installed():
    """Installs the wheel if needed. Importing it here would crash (see gl_preload)."""
    import importlib.util
    if importlib.util.find_spec("pySPlisHSPlasH") is None or importlib.util.find_spec("numpy") is None:
        subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", *PACKAGES], check=True,
                       stdout=sys.stderr)


def unit_box_path():
    """The unit cube the wheel ships, the tank's geometry."""
    unit_box = os.path.join(os.path.dirname(sys.executable), "data", "models", "UnitBox.obj")
    if not os.path.exists(unit_box):
        found = glob.glob(os.path.join(sys.prefix, "**", "UnitBox.obj"), recursive=True)
        unit_box = found[0] if found else unit_box
    return unit_box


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
            "translation": [t / 2 for t in tank(spacing)],
            "scale": list(tank(spacing)),
            "isDynamic": False,
            "isWall": True,
            "mapInvert": True,
            "mapThickness": 0.0,
            # The volume map's cells follow the particles (40 x 30 x 15 at 0.025 m):
            # with the coarse map at 0.0125 m particles leak into the walls and the
            # run crawls ("Particle in boundary" every step, measured).
            "mapResolution": [round(n * 0.025 / spacing) for n in (40, 30, 15)],
        }],
        # SPlisHSPlasH fills round(size/d) - 1 particles per side from start + d and
        # keeps them a diameter d from its walls: a block from 0 to n d + d holds
        # soak's n particles per side (20 x 40 x 20 at 0.025 m), each d/2 further in.
        "FluidBlocks": [{"denseMode": 0, "start": [0.0, 0.0, 0.0],
                         "end": [COLUMN_WIDTH + spacing, 2 * COLUMN_WIDTH + spacing, COLUMN_WIDTH + spacing]}],
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--method", choices=sorted(METHODS), required=True)
    ap.add_argument("--spacing", type=float, default=0.025)
    ap.add_argument("--until", type=float, default=0.5)
    args = ap.parse_args()

    ensure_installed()
    unit_box = unit_box_path()
    work = tempfile.mkdtemp(prefix=f"soak-peer-{args.method}-")
    scene_path = os.path.join(work, "scene.json")
    with open(scene_path, "w") as f:
        json.dump(scene(args.method, args.spacing, unit_box), f, indent=1)

    # The wheel's libGLdispatch crashes beside the system libGLX at import: run
    # this script again in a child with the system's copy preloaded.
    if os.environ.get("SOAK_PEER_CHILD") != "1":
        env = dict(os.environ, SOAK_PEER_CHILD="1")
        preload = gl_preload()
        if preload:
            env["LD_PRELOAD"] = preload
        proc = subprocess.run([sys.executable] + sys.argv, env=env, capture_output=True, text=True)
        return report(args, proc, work)
    return run(args, scene_path, work)


def report(args, proc, work):
    """The child's JSON line, timed by SPlisHSPlasH's own log (the sum of its steps)."""
    log = proc.stdout + proc.stderr
    with open(os.path.join(work, "splash.log"), "w") as f:
        f.write(log)
    lines = [l for l in proc.stdout.splitlines() if l.startswith('{"method"')]
    if proc.returncode != 0 or not lines:
        print(json.dumps({"method": args.method, "error": f"peer exited {proc.returncode}", "log_tail": log[-2000:]}))
        return 1
    result = json.loads(lines[-1])

    def number(pattern):
        m = re.search(pattern, log)
        return float(m.group(1)) if m else None
    sum_ms = number(r"Time sum: SimStep:\s*([0-9.eE+-]+)\s*ms")
    if sum_ms is not None:
        result["process_wall_s"] = result["wall_s"]
        result["wall_s"] = sum_ms / 1000.0
    result["step_ms"] = number(r"Average time: SimStep:\s*([0-9.eE+-]+)\s*ms")
    result["neighbour_search_ms"] = number(r"Average time: neighborhood_search:\s*([0-9.eE+-]+)\s*ms")
    print(json.dumps(result))
    return 0


def run(args, scene_path, work):
    import numpy as np
    import pysplishsplash as sph

    base = sph.Exec.SimulatorBase()
    base.init(sceneFile=scene_path, useGui=False, outputDir=work, stopAt=args.until)
    time_scale = (2 * 9.81 / COLUMN_WIDTH) ** 0.5
    front, callback_s, last = [], [0.0], {}

    def after_step():
        # Timed apart, so that reading the particles is not counted as the peer's time.
        start = time.perf_counter()
        sim = sph.Simulation.getCurrent()
        t = sph.TimeManager.getCurrent().getTime()
        model = sim.getFluidModel(0)
        x = np.asarray(model.getFieldBuffer("position"))[: model.numActiveParticles()]
        near_floor = x[x[:, 1] < 2 * args.spacing, 0]
        z = (near_floor.max() if near_floor.size else 0.0) + args.spacing / 2
        front.append([float(t) * time_scale, float(z) / COLUMN_WIDTH])
        last["x"], last["t"] = x.copy(), float(t)
        callback_s[0] += time.perf_counter() - start

    base.setTimeStepCB(after_step)
    # Only the steps are timed: building the volume maps takes seconds and is not simulation.
    base.initSimulation()
    start = time.perf_counter()
    base.runSimulation()
    wall = time.perf_counter() - start - callback_s[0]
    base.cleanup()
    x = last.get("x")
    d = args.spacing
    box = tank(d)
    escaped = 0 if x is None else int(((x[:, 0] < -d) | (x[:, 0] > box[0] + d) | (x[:, 1] < -d)
                                       | (x[:, 2] < -d) | (x[:, 2] > box[2] + d)).sum())
    steps = len(front)
    simulated = last.get("t", 0.0)
    print(json.dumps({
        "method": args.method,
        "particles": 0 if x is None else int(x.shape[0]),
        "steps": steps,
        "wall_s": wall,
        "mean_dt_s": simulated / max(steps, 1),
        "simulated_s": simulated,
        "front": front,
        "escaped": escaped,
        "work_dir": work,
    }), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
