"""Conversions between the planner's results and tactex / visualisation messages (no rclpy)."""

import colorsys

from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from tactex_common.conversions import point, vector3, xyz
from tactex_interfaces.msg import GraspAffordance
from tactex_grasp.affordances import FILTERS


def pair_colour(rank, alpha=0.8):
    """A distinct colour per ranked pair (golden-ratio hue steps)."""
    red, green, blue = colorsys.hsv_to_rgb((rank * 0.618034) % 1.0, 0.75, 0.95)
    return ColorRGBA(r=red, g=green, b=blue, a=alpha)


def affordance_to_msg(affordance, faces):
    """GraspAffordance message of an Affordance and the planner's face list."""
    face_a, face_b = faces[affordance.face_a], faces[affordance.face_b]
    return GraspAffordance(
        face_a=affordance.face_a, face_b=affordance.face_b,
        normal_a=vector3(face_a.normal), normal_b=vector3(face_b.normal),
        centre_a=point(face_a.centre), centre_b=point(face_b.centre),
        area_a=face_a.area, area_b=face_b.area,
        boundary_a=[point(p) for p in face_a.boundary()], boundary_b=[point(p) for p in face_b.boundary()],
        **{name: float(affordance.filters.get(name, 0.0)) for name in FILTERS if name != 'approach'},
        approach_filter=float(affordance.filters.get('approach', 0.0)),
        score=affordance.score, centre_term=affordance.centre, width=affordance.width,
        overlap_area=affordance.overlap_area,
        grasp_point_a=point(affordance.grasp_point_a), grasp_point_b=point(affordance.grasp_point_b),
        approach=vector3(affordance.approach))


def affordance_dict(msg, rank):
    """JSON-ready summary of a GraspAffordance message."""
    return {'rank': rank, 'score': msg.score, 'centre_term': msg.centre_term, 'faces': [msg.face_a, msg.face_b],
            'filters': {'parallelism': msg.parallelism, 'face_size': msg.face_size,
                        'mutual_visibility': msg.mutual_visibility, 'face_distance': msg.face_distance,
                        'approach': msg.approach_filter},
            'width': msg.width, 'overlap_area': msg.overlap_area, 'areas': [msg.area_a, msg.area_b],
            'grasp_points': [xyz(msg.grasp_point_a).tolist(), xyz(msg.grasp_point_b).tolist()],
            'approach': xyz(msg.approach).tolist(),
            'normals': [xyz(msg.normal_a).tolist(), xyz(msg.normal_b).tolist()]}


def _face_marker(boundary, header, marker_id, colour):
    """TRIANGLE_LIST fan of a convex face boundary."""
    marker = Marker(header=header, ns='faces', id=marker_id, type=Marker.TRIANGLE_LIST, action=Marker.ADD,
                    color=colour)
    marker.pose.orientation.w = 1.0
    marker.scale = Vector3(x=1.0, y=1.0, z=1.0)
    for i in range(1, len(boundary) - 1):
        marker.points.extend([boundary[0], boundary[i], boundary[i + 1]])
    return marker


def markers(affordances, header, sphere_diameter=0.012):
    """MarkerArray as in the paper's Fig. 3: each pair's faces in one colour, black spheres at the grasp points.

    The first marker clears what an earlier request drew.
    """
    array = MarkerArray(markers=[Marker(header=header, action=Marker.DELETEALL)])
    spheres = Marker(header=header, ns='grasp_points', id=0, type=Marker.SPHERE_LIST, action=Marker.ADD,
                     color=ColorRGBA(r=0.0, g=0.0, b=0.0, a=1.0))
    spheres.pose.orientation.w = 1.0
    spheres.scale = Vector3(x=sphere_diameter, y=sphere_diameter, z=sphere_diameter)
    for rank, msg in enumerate(affordances):
        colour = pair_colour(rank)
        array.markers.append(_face_marker(list(msg.boundary_a), header, 2 * rank, colour))
        array.markers.append(_face_marker(list(msg.boundary_b), header, 2 * rank + 1, colour))
        spheres.points.extend([Point(x=p.x, y=p.y, z=p.z) for p in (msg.grasp_point_a, msg.grasp_point_b)])
    array.markers.append(spheres)
    return array
