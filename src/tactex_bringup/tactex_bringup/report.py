"""Figures of a recorded exploration, like the paper's Fig. 2: the hand on the object beside the oriented
point set, and the coverage curve. Offline: reads only the bag (and, for the coverage metric, the mesh)."""

from pathlib import Path

import numpy as np

from tactex_bringup import evaluation
from tactex_bringup.bag_io import SCENE_KEYS, exploration_start, last_message, read_summary
from tactex_common.conversions import cloud_from_msg
from tactex_common.stdio import quiet_c_output
from tactex_sim.hand_description import default_urdf_path

# What the report reads of a run summary: the scene, and the run's length and strategy for the coverage curve.
REPORT_KEYS = SCENE_KEYS + ('sim_time_s', 'strategy')

with quiet_c_output():   # pybullet prints its build time on import
    import pybullet
    from pybullet_utils.bullet_client import BulletClient


def _last_messages(bag):
    """Final contact_cloud and joint_states of the bag, and the sim time of its first control step."""
    cloud, joints = last_message(bag, 'contact_cloud'), last_message(bag, 'joint_states')
    if cloud is None or joints is None:
        raise ValueError(f'{bag} holds no contact_cloud or joint_states')
    return cloud, joints, exploration_start(bag)


def report_summary(bag):
    """(summary, SceneObject) of an explored bag: its summary.json with REPORT_KEYS, a scene that loads and a
    positive sim_time_s; ValueError naming the file and the key otherwise."""
    path = Path(bag) / 'summary.json'
    summary = read_summary(bag, REPORT_KEYS)
    scene = evaluation.scene_from_summary(summary, path)
    sim_time = summary['sim_time_s']
    if not (evaluation.is_number(sim_time) and sim_time > 0):
        raise ValueError(f'{path}: sim_time_s must be a positive number of seconds, got {sim_time!r}')
    return summary, scene


def render_scene(scene, joints, width=640, height=480):
    """RGB image of the hand in its final configuration on the SceneObject (PyBullet's software renderer)."""
    with quiet_c_output():   # and its connection banner
        client = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        hand = client.loadURDF(default_urdf_path(), useFixedBase=True)
        names = {client.getJointInfo(hand, i)[1].decode(): i for i in range(client.getNumJoints(hand))}
        for name, position in zip(joints.name, joints.position):
            if name in names:
                client.resetJointState(hand, names[name], position)
        visual = client.createVisualShape(pybullet.GEOM_MESH, fileName=scene.mesh_path, meshScale=[scene.scale] * 3,
                                          rgbaColor=[0.85, 0.75, 0.55, 1])
        client.createMultiBody(baseMass=0, baseVisualShapeIndex=visual, basePosition=scene.position,
                               baseOrientation=scene.orientation)
        target = np.array(scene.position)
        view = client.computeViewMatrix(cameraEyePosition=(target + [0.22, -0.3, 0.2]).tolist(),
                                        cameraTargetPosition=target.tolist(), cameraUpVector=[0, 0, 1])
        projection = client.computeProjectionMatrixFOV(fov=45, aspect=width / height, nearVal=0.01, farVal=3.0)
        image = client.getCameraImage(width, height, view, projection, renderer=pybullet.ER_TINY_RENDERER)[2]
        return np.reshape(image, (height, width, 4))[:, :, :3]
    finally:
        client.disconnect()


def exploration_report(bag, out_dir, normal_length=0.006):
    """Write ``exploration.png`` (scene, oriented point set, coverage curve) for a bag; return its path."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    bag, out_dir = Path(bag), Path(out_dir)
    summary, scene_object = report_summary(bag)
    cloud, joints, start = _last_messages(bag)
    points, normals, stamps, _ = cloud_from_msg(cloud)
    stamps = stamps - start
    figure = plt.figure(figsize=(15, 5))
    scene = figure.add_subplot(1, 3, 1)
    scene.imshow(render_scene(scene_object, joints))
    scene.set_axis_off()
    scene.set_title(f"{summary['object']}: final hand configuration")
    cloud_axes = figure.add_subplot(1, 3, 2, projection='3d')
    cloud_axes.scatter(*points.T, s=2, c=stamps, cmap='viridis')
    tips = points + normal_length * normals
    for base, tip in zip(points, tips):
        cloud_axes.plot(*np.stack([base, tip]).T, color='0.4', linewidth=0.4)
    span = (points.max(axis=0) - points.min(axis=0)).max() / 2 if len(points) else 0.1
    centre = points.mean(axis=0) if len(points) else np.zeros(3)
    cloud_axes.set(xlim=(centre[0] - span, centre[0] + span), ylim=(centre[1] - span, centre[1] + span),
                   zlim=(centre[2] - span, centre[2] + span), title=f'{len(points)} oriented contacts')
    curve_axes = figure.add_subplot(1, 3, 3)
    samples = evaluation.surface_samples(scene_object.world_mesh())
    times = np.linspace(0.0, summary['sim_time_s'], 61)
    for radius in (0.005, 0.010):
        curve_axes.plot(times, evaluation.coverage_curve(points, stamps, samples, radius, times),
                        label=f'coverage@{radius * 1000:.0f}mm')
    curve_axes.legend()
    curve_axes.set(xlabel='sim time [s]', ylabel='coverage', ylim=(0, 1), title=summary['strategy'])
    figure.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / 'exploration.png'
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path
