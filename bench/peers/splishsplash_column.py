#!/usr/bin/env python3
"""Run SPlisHSPlasH's DFSPH on soak's resting column (the built-in `hydrostatic`).

What a peer's implicit solver scores on the figures of `soak validate
hydrostatic`: 1 m of water, 10 x 40 x 10 particles at 0.025 m in a 0.25 m
square tank, run 3 s from rest. Every 0.25 s it prints one JSON line: the
largest and mean speed, the water's kinetic energy, the free surface (the
highest particle of each lattice column, averaged, plus half a spacing, as
soak measures it) and the time step. The last line adds the surface drift
over the rest period (1 s to 3 s) relative to the depth.

Uses the helpers of splishsplash.py (pip install, the libGL preload).

Usage: splishsplash_column.py [--max-dt 0.0016] [--viscosity 0.01] [--until 3]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import splishsplash as peer  # noqa: E402

SPACING = 0.025
COLUMN = (0.25, 1.0, 0.25)
TANK_HEIGHT = 1.2
SETTLE_S = 1.0
REST_DENSITY = 1000.0
# Akinci et al. 2012 boundary particles, as soak's walls (its volume maps
# crawled on this column: "particle in boundary" every step).
AKINCI_2012 = 0


def scene(args, unit_box):
    d = SPACING
    config = {
        "particleRadius": d / 2, "simulationMethod": peer.METHODS["dfsph"], "gravitation": [0, -9.81, 0],
        "boundaryHandlingMethod": AKINCI_2012,
        "cflMethod": 1, "cflFactor": 1, "cflMaxTimeStepSize": args.max_dt, "timeStepSize": 0.001,
        "DFSPH": {"minIterations": 2, "maxIterations": 100, "maxError": 0.05,
                  "maxIterationsV": 100, "maxErrorV": 0.1, "enableDivergenceSolver": True},
    }
    material = {"id": "Fluid", "density0": REST_DENSITY, "viscosityMethod": 1, "viscosity": args.viscosity}
    # As in splishsplash.py: its particles keep a diameter from its walls, so
    # its tank is one spacing wider per horizontal axis for the same 10 x 10.
    tank = (COLUMN[0] + d, TANK_HEIGHT, COLUMN[2] + d)
    wall = {"geometryFile": unit_box, "translation": [t / 2 for t in tank], "scale": list(tank),
            "isDynamic": False, "isWall": True, "mapInvert": True, "mapThickness": 0.0,
            "mapResolution": [round(t / d) for t in tank]}
    block = {"denseMode": 0, "start": [0.0, 0.0, 0.0], "end": [COLUMN[0] + d, COLUMN[1] + d, COLUMN[2] + d]}
    return {"Configuration": config, "Materials": [material], "RigidBodies": [wall], "FluidBlocks": [block]}


def surface(x, np):
    keys = np.floor(x[:, [0, 2]] / SPACING).astype(int)
    top = {}
    for (i, k), y in zip(map(tuple, keys), x[:, 1]):
        top[(i, k)] = max(top.get((i, k), -1e9), y)
    return float(np.mean(list(top.values()))) + SPACING / 2


def pressure_rel_l2(model, n, x, surface_m, dt, np):
    """√(Σ (p_i − ρ0 g (H − y_i))² / Σ (ρ0 g (H − y_i))²), as soak's `pressure_rel_l2`.
    Its DFSPH keeps κ = ρ0 p/ρ² (its pressure forces sum over volumes, not
    masses) times Δt² between steps (TimeStepDFSPH.cpp)."""
    kappa = np.asarray(model.getFieldBuffer("p / rho^2"))[:n] / (dt * dt)
    rho = np.asarray(model.getFieldBuffer("density"))[:n]
    expected = REST_DENSITY * 9.81 * np.clip(surface_m - x[:, 1], 0.0, None)
    pressure = kappa * rho * rho / REST_DENSITY
    return float(np.sqrt(((pressure - expected) ** 2).sum() / (expected ** 2).sum()))


def run(args, scene_path):
    import numpy as np
    import pysplishsplash as sph

    base = sph.Exec.SimulatorBase()
    base.init(sceneFile=scene_path, useGui=False, outputDir=os.path.dirname(scene_path), stopAt=args.until)
    state = {"next": 0.0, "steps": 0, "settled": None}

    def after_step():
        state["steps"] += 1
        t = sph.TimeManager.getCurrent().getTime()
        model = sph.Simulation.getCurrent().getFluidModel(0)
        n = model.numActiveParticles()
        if state["settled"] is None and t >= SETTLE_S:
            state["settled"] = surface(np.asarray(model.getFieldBuffer("position"))[:n], np)
        if t + 1e-9 < state["next"] and t + 1e-9 < args.until:
            return
        state["next"] += 0.25
        x = np.asarray(model.getFieldBuffer("position"))[:n]
        speed = np.linalg.norm(np.asarray(model.getFieldBuffer("velocity"))[:n], axis=1)
        dt = float(sph.TimeManager.getCurrent().getTimeStepSize())
        line = {"t": round(float(t), 4), "steps": state["steps"], "particles": int(n),
                "max_speed_m_s": float(speed.max()), "mean_speed_m_s": float(speed.mean()),
                "kinetic_energy_j": float(0.5 * REST_DENSITY * SPACING ** 3 * (speed ** 2).sum()),
                "surface_m": surface(x, np), "dt_s": dt,
                "pressure_rel_l2": pressure_rel_l2(model, n, x, surface(x, np), dt, np)}
        if state["settled"] is not None:
            line["surface_drift_rel"] = abs(line["surface_m"] - state["settled"]) / COLUMN[1]
        print(json.dumps(line), flush=True)

    base.setTimeStepCB(after_step)
    base.initSimulation()
    base.runSimulation()
    base.cleanup()
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-dt", type=float, default=0.0016, help="cflMaxTimeStepSize (soak's sag bound at 0.025 m)")
    ap.add_argument("--viscosity", type=float, default=0.01, help="its standard viscosity (viscosityMethod 1)")
    ap.add_argument("--until", type=float, default=3.0)
    args = ap.parse_args()
    peer.ensure_installed()
    if os.environ.get("SOAK_PEER_CHILD") != "1":
        env = dict(os.environ, SOAK_PEER_CHILD="1")
        preload = peer.gl_preload()
        if preload:
            env["LD_PRELOAD"] = preload
        return subprocess.run([sys.executable] + sys.argv, env=env).returncode
    work = tempfile.mkdtemp(prefix="soak-peer-column-")
    scene_path = os.path.join(work, "scene.json")
    with open(scene_path, "w") as f:
        json.dump(scene(args, peer.unit_box_path()), f, indent=1)
    return run(args, scene_path)


if __name__ == "__main__":
    sys.exit(main())
