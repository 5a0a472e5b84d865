"""ROS 2 shell of the grasp-affordance planner: the GetGraspAffordances service and its markers.

An empty request cloud means the latest ``contact_cloud`` of the tactile node. Every request is validated;
a malformed one is answered with success=false and a message, never an exception.
"""

import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from tactex_common.conversions import cloud_from_msg
from tactex_common.node_main import run_node
from tactex_common.parameters import declare
from tactex_common.qos import LOCKSTEP
from tactex_grasp.affordances import (DEFAULT_MAX_PAIRS, PARAMETER_NAMES, PARAMETER_RANGES, PlanningError,
                                     check_parameters, plan_grasps, replace_parameters)
from tactex_grasp.grasp_msgs import affordance_to_msg, markers
from tactex_grasp.hand_model import PinchModel, default_parameters
from tactex_grasp.requests import DEFAULT_MAX_POINTS, DEFAULT_MIN_POINTS, resolve_request, validate_points
from tactex_interfaces.srv import GetGraspAffordances
from tactex_sim.hand_description import default_urdf_path

_MARKER_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class GraspNode(Node):
    """Serves get_grasp_affordances; keeps the latest contact_cloud for requests without a cloud."""

    def __init__(self):
        super().__init__('grasp')
        urdf_path = declare(self, 'urdf_path', str(default_urdf_path()), 'Hand URDF the thresholds derive from.')
        defaults = default_parameters(urdf_path, PinchModel(urdf_path))
        values = {name: declare(self, name, getattr(defaults, name),
                                f'Planner threshold {name} (default derived from the hand URDF).',
                                minimum=PARAMETER_RANGES[name][0], maximum=PARAMETER_RANGES[name][1])
                  for name in PARAMETER_NAMES}
        values['approach_hint'] = tuple(declare(self, 'approach_hint', list(defaults.approach_hint),
                                                'Direction the hand prefers to approach in (in world_frame).'))
        self._defaults = replace_parameters(defaults, values)
        error = check_parameters(self._defaults)
        if error:
            raise ValueError(error)
        self._max_results = declare(self, 'max_results', 10, 'Affordances returned when a request asks for 0.',
                                    minimum=1, maximum=10000)
        self._min_points = declare(self, 'min_points', DEFAULT_MIN_POINTS, 'Smallest point set a request may carry.',
                                   minimum=3, maximum=1000000)
        self._max_points = declare(self, 'max_points', DEFAULT_MAX_POINTS, 'Largest point set a request may carry.',
                                   minimum=3, maximum=10000000)
        self._max_pairs = declare(self, 'max_candidate_pairs', DEFAULT_MAX_PAIRS, 'Most face pairs one request may '
                                  'bring to the filter pipeline; a point set whose faces would form more is refused '
                                  '(time and memory grow with them).', minimum=1, maximum=100000000)
        if self._min_points > self._max_points:
            raise ValueError(f"parameter 'min_points' ({self._min_points}) exceeds 'max_points' "
                             f'({self._max_points}): every request would be refused')
        self._frame_id = declare(self, 'world_frame', 'world', 'Frame of the request clouds, the approach hint, '
                                 'the affordances and the markers.')
        self._latest = None
        self.create_subscription(PointCloud2, 'contact_cloud', self._on_cloud, LOCKSTEP)
        self._markers_pub = self.create_publisher(MarkerArray, 'grasp_markers', _MARKER_QOS)
        self.create_service(GetGraspAffordances, 'get_grasp_affordances', self._serve)

    def _on_cloud(self, msg):
        self._latest = msg

    def _serve(self, request, response):
        try:
            return self._answer(request, response)
        except Exception as error:  # a request must never take the node down  # noqa: BLE001
            self.get_logger().error(f'request failed: {error!r}')
            response.success, response.message = False, f'internal error: {error}'
            response.affordances = []
            return response

    def _answer(self, request, response):
        response.success = False
        cloud = request.cloud
        if int(cloud.width) * int(cloud.height) == 0:
            if self._latest is None:
                response.message = 'empty request cloud and no contact_cloud received yet'
                return response
            cloud = self._latest
        frame = cloud.header.frame_id or self._frame_id
        if frame != self._frame_id:
            response.message = (f"cloud in frame '{frame}', the approach hint in '{self._frame_id}' (parameter "
                                'world_frame): transform the cloud first')
            return response
        response.header = Header(stamp=cloud.header.stamp, frame_id=frame)
        try:
            points, normals, _, _ = cloud_from_msg(cloud)
        except ValueError as error:
            response.message = f'malformed point cloud: {error}'
            return response
        error = validate_points(points, normals, self._min_points, self._max_points)
        if not error:
            params, limit, error = resolve_request(self._defaults, request.max_results, self._max_results,
                                                   request.override_names, request.override_values)
        if error:
            response.message = error
            return response
        started = time.perf_counter()
        try:
            result = plan_grasps(points, normals, params, max_results=limit, max_pairs=self._max_pairs)
        except PlanningError as error:
            response.message = f'refused: {error}'
            return response
        response.affordances = [affordance_to_msg(a, result.faces) for a in result.affordances]
        response.point_count, response.face_count = len(points), len(result.faces)
        response.compute_time = time.perf_counter() - started
        response.success = True
        response.message = (f'{len(result.affordances)} affordances from {len(result.faces)} faces of '
                            f'{len(points)} points in {response.compute_time * 1e3:.0f} ms')
        self._markers_pub.publish(markers(response.affordances, response.header))
        return response


def main(args=None):
    """Run the grasp node."""
    run_node(GraspNode, args)


if __name__ == '__main__':
    main()
