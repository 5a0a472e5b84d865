"""PNG rendering of grasp affordances as in the paper's Fig. 3 (pure: matplotlib, Agg)."""

import colorsys

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
import numpy as np  # noqa: E402


def _colour(rank):
    """Same hue sequence as the MarkerArray (golden-ratio steps)."""
    return colorsys.hsv_to_rgb((rank * 0.618034) % 1.0, 0.75, 0.95)


def render(path, points, affordances, title=''):
    """Write a PNG: contacts in grey, each affordance's two faces in one colour, black grasp points.

    ``affordances`` are dicts with 'boundaries' ([[3-vectors], [3-vectors]]) and 'grasp_points' (2 × 3).
    """
    figure = plt.figure(figsize=(7, 6), dpi=120)
    axes = figure.add_subplot(projection='3d')
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    axes.scatter(*points.T, s=2, c='0.6', depthshade=False)
    for rank, affordance in enumerate(affordances):
        faces = [np.asarray(b, dtype=float) for b in affordance['boundaries']]
        axes.add_collection3d(Poly3DCollection(faces, facecolors=[_colour(rank)] * 2, edgecolors='k',
                                               linewidths=0.3, alpha=0.75))
        grasp = np.asarray(affordance['grasp_points'], dtype=float)
        axes.scatter(*grasp.T, s=40, c='k', depthshade=False)
        axes.text(*grasp.mean(axis=0), f' {rank + 1}', fontsize=8)
    if len(points):
        centre, half = points.mean(axis=0), max(np.ptp(points, axis=0).max() / 2, 1e-3)
        for setter, c in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), centre):
            setter(c - half, c + half)
    axes.set_xlabel('x [m]')
    axes.set_ylabel('y [m]')
    axes.set_zlabel('z [m]')
    axes.set_title(title or f'{len(affordances)} grasp affordances')
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
