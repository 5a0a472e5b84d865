"""ROS 2 shell of object recognition: FitSuperquadric, ReconstructSurface and Recognize services.

Requests carry an optional PointCloud2 with outward normals, like ``contact_cloud``; an empty one means the
latest ``contact_cloud`` received. Every failure is answered with success=false and a message.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
from geometry_msgs.msg import Point, Pose, Quaternion
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from shape_msgs.msg import Mesh, MeshTriangle

from tactex_common.conversions import cloud_from_msg, vector3
from tactex_common.node_main import run_node
from tactex_common.parameters import declare
from tactex_common.qos import LOCKSTEP
from tactex_interfaces.srv import FitSuperquadric, Recognize, ReconstructSurface
from tactex_recog.reconstruction import PoissonConfig, check_oriented_points, poisson_surface
from tactex_recog.recognition import ModelDatabase, tactile_model
from tactex_recog.superquadric import fit_superquadric


class RecognitionNode(Node):
    """Serves superquadric fits, Poisson surfaces and recognition of tactile point sets."""

    def __init__(self):
        super().__init__('recognition')
        self._min_points = declare(self, 'min_points', 30, 'Fewest contacts a request may carry.',
                                   minimum=11, maximum=100000)
        # The fits and Poisson's octree grow with the points, and the node answers one request at a time.
        self._max_points = declare(self, 'max_points', 50000, 'Most contacts a request may carry.',
                                   minimum=100, maximum=10000000)
        if self._min_points > self._max_points:
            raise ValueError(f"parameter 'min_points' ({self._min_points}) exceeds 'max_points' "
                             f'({self._max_points}): every request would be refused')
        self._poisson = PoissonConfig(
            depth=declare(self, 'poisson_depth', 6, 'Octree depth of the Poisson reconstruction.',
                          minimum=3, maximum=10),
            scale=declare(self, 'poisson_scale', 1.3, "Poisson's reconstruction cube over the points' bounding "
                          'box (ratio).', minimum=1.0, maximum=3.0),
            density_quantile=declare(self, 'density_quantile', 0.02,
                                     'Fraction of lowest-density Poisson vertices removed.',
                                     minimum=0.0, maximum=0.49),
            shape_prior=declare(self, 'shape_prior', True, 'Complete the unexplored surface from a '
                                'superquadric fit before Poisson (when the fit explains the contacts).'),
            prior_min_inliers=declare(self, 'prior_min_inliers', 0.95, 'Fewest contacts (fraction) the '
                                      'superquadric must explain to serve as the shape prior.',
                                      minimum=0.0, maximum=1.0),
            prior_gap=declare(self, 'prior_gap', 0.008, 'Prior samples only this far from any contact [m].',
                              minimum=0.001, maximum=0.1),
            prior_hull_margin=declare(self, 'prior_hull_margin', 0.2, "Prior samples at most this times the "
                                      "contacts' extent outside their convex hull.", minimum=0.0, maximum=1.0),
            prior_samples=declare(self, 'prior_samples', 3000, 'Superquadric surface samples the prior is chosen '
                                  'from.', minimum=100, maximum=100000))
        self._seed = declare(self, 'seed', 0, 'Seed of the superquadric search.', minimum=0, maximum=2**31 - 1)
        database_path = declare(self, 'database_path', '', 'Model database JSON (tactex recog learn); '
                                '"" = none, Recognize then fails.')
        self._database = None
        if database_path:
            if not Path(database_path).is_file():
                raise FileNotFoundError(f"parameter 'database_path': no such file {database_path}")
            self._database = ModelDatabase.load(database_path)
        self._latest = None
        self.create_subscription(PointCloud2, 'contact_cloud', self._on_cloud, LOCKSTEP)
        self.create_service(FitSuperquadric, 'fit_superquadric', self._fit)
        self.create_service(ReconstructSurface, 'reconstruct_surface', self._reconstruct)
        self.create_service(Recognize, 'recognize', self._recognize)

    def _on_cloud(self, msg):
        self._latest = msg

    def _cloud(self, request_cloud):
        """(header, points, outward normals) of the request's cloud or the latest contact_cloud."""
        cloud = request_cloud
        if cloud.width * cloud.height == 0:
            if self._latest is None:
                raise ValueError('the request has no cloud and no contact_cloud has been received')
            cloud = self._latest
        points, normals, _, _ = cloud_from_msg(cloud)
        points, normals = check_oriented_points(points, normals, self._min_points, self._max_points)
        return cloud.header, points, normals

    def _fit(self, request, response):
        try:
            header, points, normals = self._cloud(request.cloud)
            fit = fit_superquadric(points, normals if request.use_normals else None, seed=self._seed)
        except ValueError as error:
            return _failed(response, error)
        model = fit.model
        response.success = True
        response.header = header
        response.sizes = vector3(model.sizes)
        response.epsilon1, response.epsilon2 = (float(e) for e in model.epsilons)
        response.pose = Pose(position=Point(x=model.center[0], y=model.center[1], z=model.center[2]),
                             orientation=Quaternion(x=model.rotation[0], y=model.rotation[1],
                                                    z=model.rotation[2], w=model.rotation[3]))
        response.fit_error = fit.error
        response.inlier_fraction = fit.inlier_fraction
        response.point_count = len(points)
        return response

    def _reconstruct(self, request, response):
        try:
            if not np.isfinite(request.density_quantile):
                raise ValueError(f'density_quantile must be finite, got {request.density_quantile}')
            config = replace(
                self._poisson, depth=request.depth or self._poisson.depth,
                density_quantile=(request.density_quantile if request.density_quantile >= 0.0
                                  else self._poisson.density_quantile))
            header, points, normals = self._cloud(request.cloud)
            prior = fit_superquadric(points, normals, seed=self._seed) if config.shape_prior else None
            mesh = poisson_surface(points, normals, config, prior=prior)
        except ValueError as error:
            return _failed(response, error)
        response.success = True
        response.header = header
        response.mesh = Mesh(triangles=[MeshTriangle(vertex_indices=[int(i) for i in face]) for face in mesh.faces],
                             vertices=[Point(x=float(v[0]), y=float(v[1]), z=float(v[2])) for v in mesh.vertices])
        response.point_count = len(points)
        return response

    def _recognize(self, request, response):
        try:
            if self._database is None or not self._database.entries:
                raise ValueError("no model database: set the parameter 'database_path'")
            _, points, normals = self._cloud(request.cloud)
            result = self._database.recognize(
                tactile_model(points, normals, poisson=self._poisson, seed=self._seed).descriptor)
        except ValueError as error:
            return _failed(response, error)
        alternatives = result.ranking[1:]
        if request.max_alternatives:
            alternatives = alternatives[:request.max_alternatives]
        response.success = True
        response.label, response.confidence = result.label, result.confidence
        response.alternative_labels = [a[0] for a in alternatives]
        response.alternative_confidences = [a[1] for a in alternatives]
        response.point_count = len(points)
        return response


def _failed(response, error):
    response.success = False
    response.message = str(error)
    return response


def main(args=None):
    """Entry point of the ``recognition`` node."""
    run_node(RecognitionNode, args)


if __name__ == '__main__':
    main()
