"""Benchmarks of the recognition core: superquadric fits, Poisson reconstruction, recognition.

Writes ``bench/results/recognition*.json``, a markdown table and PNG plots. Ground-truth meshes are used
here only to make test objects and to score results, never by the recognition code itself.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

# Procedural variants next to the built-ins; every object is 8-20 cm so the hand can explore it.
PROCEDURAL = {
    'cube': lambda: trimesh.creation.box(extents=(0.08, 0.08, 0.08)),
    'ellipsoid': lambda: _ellipsoid((0.05, 0.035, 0.03)),
    'capsule': lambda: trimesh.creation.capsule(height=0.06, radius=0.025, count=(32, 32)),
    'cone': lambda: trimesh.creation.cone(radius=0.045, height=0.09, sections=48),
    'slab': lambda: trimesh.creation.box(extents=(0.10, 0.09, 0.03)),
}
BUILTINS = ('receiver', 'box', 'cylinder', 'sphere', 'duck')


def _ellipsoid(radii):
    mesh = trimesh.creation.icosphere(subdivisions=4)
    mesh.apply_scale(radii)
    return mesh


def object_mesh(name):
    """Ground-truth mesh of a benchmark object centred at the origin (for making variants and metrics only)."""
    if name in PROCEDURAL:
        return PROCEDURAL[name]()
    from tactex_sim.objects import resolve_object
    mesh = resolve_object(name).world_mesh()
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    return mesh


def posed_object_file(name, rotation_deg, directory):
    """Write ``name`` rotated by xyz Euler angles [deg] as an .obj under ``directory`` and return its path."""
    mesh = object_mesh(name).copy()
    mesh.apply_transform(_rotation_matrix(rotation_deg))
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    tag = '_'.join(str(int(a)) for a in rotation_deg)
    path = Path(directory) / f'{name}__r{tag}.obj'
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists():
        mesh.export(path)
    return str(path)


def _rotation_matrix(rotation_deg):
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_euler('xyz', rotation_deg, degrees=True).as_matrix()
    return matrix


def run_explorations(jobs, bag_root, max_parallel=2, sim_time=60.0, log=print):
    """Run ``tactex explore`` for each job dict (label, object, seed, rotation), at most ``max_parallel`` at once.

    Existing bags are reused. Returns the jobs with a ``bag`` key for those that succeeded.
    """
    bag_root = Path(bag_root)
    bag_root.mkdir(parents=True, exist_ok=True)
    tactex = str(Path(sys.executable).with_name('tactex'))
    pending, running, done = list(jobs), [], []
    while pending or running:
        while pending and len(running) < max_parallel:
            job = pending.pop(0)
            bag = bag_root / f"{job['label']}-seed{job['seed']}-r{'_'.join(str(int(a)) for a in job['rotation'])}"
            job = dict(job, bag=str(bag))
            if (bag / 'summary.json').exists():
                done.append(job)
                continue
            obj = posed_object_file(job['label'], job['rotation'], bag_root / 'objects')
            command = [tactex, 'explore', '--object', obj, '--sim-time', str(sim_time), '--seed', str(job['seed']),
                       '--bag', str(bag), '--no-progress']
            log(f"explore {bag.name}")
            running.append((subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE), job,
                            time.monotonic()))
        time.sleep(0.5)
        for entry in list(running):
            process, job, started = entry
            if process.poll() is None:
                continue
            running.remove(entry)
            if process.returncode == 0:
                done.append(job)
                log(f"  done {Path(job['bag']).name} in {time.monotonic() - started:.0f} s")
            else:
                log(f"  FAILED {Path(job['bag']).name}: {process.stderr.read().decode()[-300:]}")
    return done
