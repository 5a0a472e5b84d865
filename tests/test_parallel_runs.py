"""Two explorations at once, on different objects: each succeeds and its bag holds only its own run."""

import json
import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from tactex_bringup.bag_io import read_messages_rosbags
from tactex_common.conversions import cloud_from_msg, ns_from_time

REPO = Path(__file__).resolve().parents[1]
CENTER = np.array([0.0, 0.0, 0.25])  # every built-in object's bounding-box centre
# sensor noise, pad thickness, and a finger sinking in at a fast first impact [m]: up to 6.8 mm measured with
# Bullet's contact threshold 0.02, 7.7 mm with the default 0.01 (README, Contact threshold)
TOLERANCE = 0.008


def surface_distance(name, points):
    """Per point: its distance to the surface of the built-in ``name`` (box 10x7x5 cm, sphere r 4 cm) [m]."""
    rel = points - CENTER
    if name == 'sphere':
        return np.abs(np.linalg.norm(rel, axis=1) - 0.04)
    offset = np.abs(rel) - np.array([0.05, 0.035, 0.025])  # per axis, beyond (> 0) or inside (< 0) a face
    outside = np.linalg.norm(np.maximum(offset, 0.0), axis=1)
    return np.where(outside > 0.0, outside, -np.max(offset, axis=1))


def on_own_surface(name, points):
    """Per point: does it lie within TOLERANCE of the surface of the built-in ``name``?"""
    return surface_distance(name, points) < TOLERANCE


@pytest.mark.timeout(400)
def test_two_runs_at_once_do_not_see_each_other(tmp_path):
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    runs = {}
    for name, seed in (('box', 1), ('sphere', 2)):
        runs[name] = subprocess.Popen(
            [sys.executable, '-m', 'tactex_bringup.cli', 'explore', '--object', name, '--sim-time', '4',
             '--seed', str(seed), '--bag', str(tmp_path / name), '--no-progress'],
            env=env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        outputs = {name: run.communicate(timeout=300) for name, run in runs.items()}
    finally:
        for run in runs.values():
            if run.poll() is None:
                run.kill()
                run.wait()
    for name, run in runs.items():
        assert run.returncode == 0, outputs[name][1]

    foreign = {}
    for name in runs:
        bag = tmp_path / name
        summary = json.loads((bag / 'summary.json').read_text())
        assert summary['object'] == name and Path(summary['object_mesh']).stem.startswith(name)
        messages = list(read_messages_rosbags(bag))
        stamps = {topic: [ns_from_time(m.header.stamp) for t, _, _, m in messages if t == topic]
                  for topic in ('/tactex/contacts', '/tactex/joint_states')}
        steps = summary['steps']
        period = stamps['/tactex/joint_states'][1] - stamps['/tactex/joint_states'][0]
        for topic, values in stamps.items():
            # exactly one message per step of this run: a message of the other run would repeat a step
            assert len(values) == steps + 1, topic
            assert sorted(values) == [k * period for k in range(steps + 1)], topic
        cloud = [m for t, _, _, m in messages if t == '/tactex/contact_cloud'][-1]
        points = cloud_from_msg(cloud)[0]
        assert len(points) == summary['contacts'] > 0
        foreign[name] = int(np.count_nonzero(~on_own_surface(name, points)))
        # the other object's surface would not explain the points: box and sphere are told apart
        other = 'sphere' if name == 'box' else 'box'
        own_distance, other_distance = (np.median(surface_distance(n, points)) for n in (name, other))
        assert other_distance > 4 * own_distance, (own_distance, other_distance)
    print(f'foreign contact points: {foreign}')
    assert foreign == {'box': 0, 'sphere': 0}
