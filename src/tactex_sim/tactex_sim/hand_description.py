"""URDF of the tactex hand: a human-sized five-finger hand on a 6-DOF wrist chain, with tactile sensor links.

Frames at all joints zero: the hand hangs down, fingers along world -z, palmar side (where fingers curl to)
facing world +x, thumb on the +y side. Every phalanx frame sits on its proximal joint with the same
convention (phalanx along local -z, palmar side local +x), so positive flexion about local -y curls toward +x.

Tactile sensors are links whose names end in ``_sensor``, attached by fixed joints, so the sensor model can be
read from the URDF alone: a ``<sphere>`` collision is a spherical sensor centred at the link origin; a ``<box>``
collision is a flat pad whose outer face is centred at the link origin with outward normal +z (pad +x points
along the phalanx, away from the wrist). Sensor ids are the order of the sensor links in the document. Links
are written in depth-first order with each sensor before its sibling phalanx, which is also the order of
PyBullet's link indices: palm, then per finger (thumb to little) its pads from the wrist out and its tip.

Beyond the sensor links, a ``<tactile_skin link="..."/>`` element (ignored by URDF parsers) makes the surface of
an existing link sensitive. The skinned variant of the hand (``tactile_skin``, ``urdf/tactex_hand_skin.urdf``)
carries one on every phalanx and the palm, so a contact anywhere on the hand is sensed (the pads and tips take
the contacts on their own shapes). Skins change nothing physical; their sensor ids follow the sensor links', in
document order.

Collision shapes are cylinders and spheres, not ``<capsule>``: PyBullet reads capsules but urdfdom (and so
pinocchio and RViz) drops them. Load with ``pybullet.URDF_USE_INERTIA_FROM_FILE``, otherwise PyBullet replaces
the inertia tensors below by ones guessed from the collision shapes.
"""

import dataclasses
import math
import pathlib
import xml.etree.ElementTree as ET

URDF_FILE_NAME = 'tactex_hand.urdf'
SKIN_URDF_FILE_NAME = 'tactex_hand_skin.urdf'
FOUR_FINGERS = ('index', 'middle', 'ring', 'little')
FINGERS = ('thumb',) + FOUR_FINGERS
ARM_JOINTS = ('arm_x', 'arm_y', 'arm_z', 'wrist_yaw', 'wrist_pitch', 'wrist_roll')
# Control points of the potential-field controller.
RCP_FRAMES = tuple(f'{finger}_tip_sensor' for finger in FINGERS) + ('palm_sensor',)

# Relaxed start posture of the hand joints (arm joints excluded): fingers slightly curled, thumb turned
# toward opposition.
HOME_POSITIONS = {
    **{f'{finger}_{joint}': value for finger in FOUR_FINGERS
       for joint, value in (('abduction', 0.0), ('mcp', 0.3), ('pip', 0.3), ('dip', 0.2))},
    'thumb_cmc_abduction': 0.6,
    'thumb_cmc_flexion': 0.2,
    'thumb_mcp': 0.2,
    'thumb_ip': 0.2,
}

_COLOURS = {
    'skin': '0.87 0.72 0.62 1',
    'palm': '0.80 0.66 0.57 1',
    'wrist': '0.35 0.35 0.38 1',
    'tip_sensor': '0.85 0.25 0.20 1',
    'pad_sensor': '0.20 0.45 0.85 1',
}


@dataclasses.dataclass(frozen=True)
class FingerDimensions:
    """One of the four fingers: MCP position, phalanx lengths and radius.

    The MCP sits at ``mcp_y`` across the palm and ``mcp_recess`` above the palm's distal edge (knuckles form an
    arc); ``distal`` includes the fingertip sphere.
    """

    name: str
    mcp_y: float
    mcp_recess: float
    proximal: float
    middle: float
    distal: float
    radius: float


@dataclasses.dataclass(frozen=True)
class ThumbDimensions:
    """The opposable thumb.

    The CMC sits at ``cmc_xyz`` (hand_base frame). At zero the thumb's flexion plane is turned by
    ``rest_rotation`` about the hand's long axis from the radial side toward the palm (opposition), and the
    thumb is splayed by ``splay`` from the long axis; ``thumb_cmc_abduction`` turns it further across the palm.
    """

    cmc_xyz: tuple[float, float, float] = (0.010, 0.024, -0.020)
    rest_rotation: float = math.pi / 4
    splay: float = 0.55
    metacarpal: float = 0.045
    proximal: float = 0.032
    distal: float = 0.026
    radius: float = 0.0095
    metacarpal_radius: float = 0.011


@dataclasses.dataclass(frozen=True)
class HandDimensions:
    """All dimensions (m) and masses (kg) that the URDF is generated from."""

    palm_length: float = 0.100
    palm_width: float = 0.085
    palm_thickness: float = 0.025
    wrist_radius: float = 0.024
    wrist_height: float = 0.02
    fingers: tuple[FingerDimensions, ...] = (
        FingerDimensions('index', mcp_y=0.0285, mcp_recess=0.003, proximal=0.040, middle=0.023, distal=0.018,
                         radius=0.0085),
        FingerDimensions('middle', mcp_y=0.0095, mcp_recess=0.0, proximal=0.045, middle=0.027, distal=0.020,
                         radius=0.0085),
        FingerDimensions('ring', mcp_y=-0.0095, mcp_recess=0.003, proximal=0.042, middle=0.026, distal=0.019,
                         radius=0.0085),
        FingerDimensions('little', mcp_y=-0.0285, mcp_recess=0.011, proximal=0.033, middle=0.019, distal=0.017,
                         radius=0.0080),
    )
    thumb: ThumbDimensions = ThumbDimensions()
    # Sensors: tip sphere radius = finger radius + margin; pads stand this far proud of the phalanx surface.
    tip_sensor_margin: float = 0.0005
    pad_standoff: float = 0.0005
    pad_thickness: float = 0.002
    pad_length_fraction: float = 0.7
    pad_width_fraction: float = 0.8
    palm_pad_length: float = 0.070
    palm_pad_width: float = 0.070
    palm_pad_centre_z: float = -0.055
    # A tactile skin on every phalanx and the palm (module docstring; README, Hand). The hand envelops a small
    # object: on the receiver the palm touches it 61 % of the time, the phalanx bodies 30-50 %, the 15 sensor
    # links 5-37 %. Receiver, dpf+refine, 180 s, seeds 1-10: coverage@5mm mean 0.766 with skins, 0.718 without;
    # but the baselines gain more (seeds 1-3 medians: dpf+refine +0.08, dpf +0.14, random +0.10). Both hands are
    # generated (tactex_hand.urdf, tactex_hand_skin.urdf); runs take the skinned one unless told --no-skin.
    tactile_skin: bool = False
    # Masses.
    arm_link_mass: float = 0.5
    hand_base_mass: float = 0.1
    palm_mass: float = 0.4
    knuckle_mass: float = 0.010
    proximal_mass: float = 0.025
    middle_mass: float = 0.015
    distal_mass: float = 0.010
    thumb_metacarpal_mass: float = 0.030
    thumb_proximal_mass: float = 0.020
    thumb_distal_mass: float = 0.012
    tip_sensor_mass: float = 0.002
    pad_sensor_mass: float = 0.001
    # Joint limits.
    arm_travel: float = 0.6
    arm_velocity: float = 0.3
    arm_effort: float = 300.0
    wrist_range: float = 3.1
    wrist_velocity: float = 1.5
    wrist_effort: float = 50.0
    finger_velocity: float = 2.0
    finger_effort: float = 1.5
    thumb_cmc_effort: float = 3.0


# Flexion about local -y moves a phalanx pointing along -z toward +x (the palmar side).
_FLEXION_AXIS = (0.0, -1.0, 0.0)
# Rotation taking a pad's +z (outward normal) to the phalanx's palmar +x and its +x along the phalanx (-z).
_PAD_RPY = (0.0, math.pi / 2, 0.0)


def _fmt(*values):
    """Format numbers compactly and reproducibly (no '-0')."""
    return ' '.join(f'{value:.9g}' if abs(value) >= 1e-12 else '0' for value in values)


class _UrdfWriter:
    """Builds the robot element; elements are written in the order they are added."""

    def __init__(self, name):
        self.robot = ET.Element('robot', name=name)

    def material(self, name, rgba):
        ET.SubElement(ET.SubElement(self.robot, 'material', name=name), 'color', rgba=rgba)

    def comment(self, text):
        self.robot.append(ET.Comment(f' {text} '))

    def link(self, name, mass=None, inertia=(0.0, 0.0, 0.0), com=(0.0, 0.0, 0.0), shapes=(), visual_only=(),
             material='skin'):
        """Build a link; ``shapes`` are (geometry tag, attributes, xyz), each used as collision and visual."""
        link = ET.Element('link', name=name)
        if mass is not None:
            inertial = ET.SubElement(link, 'inertial')
            ET.SubElement(inertial, 'origin', xyz=_fmt(*com), rpy='0 0 0')
            ET.SubElement(inertial, 'mass', value=_fmt(mass))
            ixx, iyy, izz = inertia
            ET.SubElement(inertial, 'inertia', ixx=_fmt(ixx), ixy='0', ixz='0', iyy=_fmt(iyy), iyz='0',
                          izz=_fmt(izz))
        for kind in ('visual', 'collision'):
            for geometry, attributes, xyz in shapes + (visual_only if kind == 'visual' else ()):
                element = ET.SubElement(link, kind)
                ET.SubElement(element, 'origin', xyz=_fmt(*xyz), rpy='0 0 0')
                ET.SubElement(ET.SubElement(element, 'geometry'), geometry,
                              {key: _fmt(*value) for key, value in attributes.items()})
                if kind == 'visual':
                    ET.SubElement(element, 'material', name=material)
        return link

    def joint(self, name, kind, parent, child, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), axis=None, limit=None):
        """Build a joint; ``limit`` is (lower, upper, velocity, effort)."""
        joint = ET.Element('joint', name=name, type=kind)
        ET.SubElement(joint, 'origin', xyz=_fmt(*xyz), rpy=_fmt(*rpy))
        ET.SubElement(joint, 'parent', link=parent)
        ET.SubElement(joint, 'child', link=child)
        if axis is not None:
            ET.SubElement(joint, 'axis', xyz=_fmt(*axis))
        if limit is not None:
            lower, upper, velocity, effort = limit
            ET.SubElement(joint, 'limit', lower=_fmt(lower), upper=_fmt(upper), velocity=_fmt(velocity),
                          effort=_fmt(effort))
        return joint

    def add(self, *elements):
        self.robot.extend(elements)

    def text(self):
        ET.indent(self.robot, space='  ')
        return '<?xml version="1.0"?>\n' + ET.tostring(self.robot, encoding='unicode') + '\n'


def _cylinder_inertia(mass, radius, length):
    """Principal moments of a solid cylinder along z about its centre."""
    transverse = mass * (3 * radius ** 2 + length ** 2) / 12
    return transverse, transverse, mass * radius ** 2 / 2


def _box_inertia(mass, size):
    """Principal moments of a solid box about its centre."""
    x, y, z = size
    return mass * (y ** 2 + z ** 2) / 12, mass * (x ** 2 + z ** 2) / 12, mass * (x ** 2 + y ** 2) / 12


def _sphere_inertia(mass, radius):
    """Principal moments of a solid sphere about its centre."""
    moment = 2 * mass * radius ** 2 / 5
    return moment, moment, moment


def _phalanx(writer, name, length, radius, mass):
    """A phalanx link along local -z from its proximal joint: cylinder plus a sphere rounding the joint."""
    centre = (0.0, 0.0, -length / 2)
    shapes = (('cylinder', {'radius': (radius,), 'length': (length,)}, centre),
              ('sphere', {'radius': (radius,)}, (0.0, 0.0, 0.0)))
    return writer.link(name, mass, _cylinder_inertia(mass, radius, length), centre, shapes)


def _finger_limit(dims, lower, upper, effort=None):
    """(lower, upper, velocity, effort) of a hand joint; effort defaults to the finger effort."""
    return lower, upper, dims.finger_velocity, dims.finger_effort if effort is None else effort


def _tip_sensor(writer, dims, finger, parent, offset, radius):
    """Spherical fingertip sensor centred ``offset`` along -z of the distal phalanx."""
    name = f'{finger}_tip_sensor'
    sphere_radius = radius + dims.tip_sensor_margin
    link = writer.link(name, dims.tip_sensor_mass, _sphere_inertia(dims.tip_sensor_mass, sphere_radius),
                       shapes=(('sphere', {'radius': (sphere_radius,)}, (0.0, 0.0, 0.0)),), material='tip_sensor')
    writer.add(writer.joint(f'{name}_joint', 'fixed', parent, name, xyz=(0.0, 0.0, -offset)), link)


def _pad_sensor(writer, dims, name, parent, xyz, rpy, length, width):
    """Flat pad sensor: frame at the centre of its outer face, +z outward, box just inside (-z)."""
    size = (length, width, dims.pad_thickness)
    centre = (0.0, 0.0, -dims.pad_thickness / 2)
    link = writer.link(name, dims.pad_sensor_mass, _box_inertia(dims.pad_sensor_mass, size), centre,
                       shapes=(('box', {'size': size}, centre),), material='pad_sensor')
    writer.add(writer.joint(f'{name}_joint', 'fixed', parent, name, xyz=xyz, rpy=rpy), link)


def _phalanx_pad(writer, dims, phalanx, length, radius):
    """Pad on the palmar side (+x) of ``phalanx``, centred along its length."""
    _pad_sensor(writer, dims, f'{phalanx}_sensor', phalanx,
                xyz=(radius + dims.pad_standoff, 0.0, -length / 2), rpy=_PAD_RPY,
                length=dims.pad_length_fraction * length, width=dims.pad_width_fraction * 2 * radius)


def _arm(writer, dims):
    writer.comment('World-fixed 6-DOF wrist chain: prismatic joint values are the world position of hand_base.')
    writer.add(writer.link('world'))
    parent = 'world'
    arm_inertia = _sphere_inertia(dims.arm_link_mass, 0.05)
    x_axis, y_axis, z_axis = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    axes = (x_axis, y_axis, z_axis, z_axis, y_axis, x_axis)
    for index, (joint, axis) in enumerate(zip(ARM_JOINTS, axes)):
        prismatic = index < 3
        child = 'hand_base' if joint == 'wrist_roll' else f'{joint}_link'
        limit = ((-dims.arm_travel, dims.arm_travel, dims.arm_velocity, dims.arm_effort) if prismatic
                 else (-dims.wrist_range, dims.wrist_range, dims.wrist_velocity, dims.wrist_effort))
        writer.add(writer.joint(joint, 'prismatic' if prismatic else 'revolute', parent, child, axis=axis,
                                limit=limit))
        if child != 'hand_base':
            writer.add(writer.link(child, dims.arm_link_mass, arm_inertia))
        parent = child
    wrist = (('cylinder', {'radius': (dims.wrist_radius,), 'length': (dims.wrist_height,)},
              (0.0, 0.0, dims.wrist_height / 2)),)
    writer.add(writer.link('hand_base', dims.hand_base_mass,
                           _cylinder_inertia(dims.hand_base_mass, dims.wrist_radius, dims.wrist_height),
                           (0.0, 0.0, dims.wrist_height / 2), visual_only=wrist, material='wrist'))


def _palm(writer, dims):
    writer.comment('Palm: box from the wrist (z = 0) to the knuckles, palmar face at +x.')
    size = (dims.palm_thickness, dims.palm_width, dims.palm_length)
    centre = (0.0, 0.0, -dims.palm_length / 2)
    writer.add(writer.joint('palm_joint', 'fixed', 'hand_base', 'palm'),
               writer.link('palm', dims.palm_mass, _box_inertia(dims.palm_mass, size), centre,
                           shapes=(('box', {'size': size}, centre),), material='palm'))
    _pad_sensor(writer, dims, 'palm_sensor', 'palm',
                xyz=(dims.palm_thickness / 2 + dims.pad_standoff, 0.0, dims.palm_pad_centre_z), rpy=_PAD_RPY,
                length=dims.palm_pad_length, width=dims.palm_pad_width)


def _thumb(writer, dims):
    thumb = dims.thumb
    writer.comment('Thumb, in opposition: CMC rotation about the hand axis, then three flexion joints.')
    cmc_inertia = _sphere_inertia(dims.knuckle_mass, thumb.metacarpal_radius)
    writer.add(
        writer.joint('thumb_cmc_abduction', 'revolute', 'palm', 'thumb_cmc', xyz=thumb.cmc_xyz,
                     rpy=(0.0, 0.0, -thumb.rest_rotation), axis=(0.0, 0.0, -1.0),
                     limit=_finger_limit(dims, 0.0, 1.6, dims.thumb_cmc_effort)),
        writer.link('thumb_cmc', dims.knuckle_mass, cmc_inertia),
        # Splaying about local x keeps local +x (the flexion direction) fixed.
        writer.joint('thumb_cmc_flexion', 'revolute', 'thumb_cmc', 'thumb_metacarpal', rpy=(thumb.splay, 0.0, 0.0),
                     axis=_FLEXION_AXIS, limit=_finger_limit(dims, -0.3, 1.0, dims.thumb_cmc_effort)),
        _phalanx(writer, 'thumb_metacarpal', thumb.metacarpal, thumb.metacarpal_radius, dims.thumb_metacarpal_mass),
        writer.joint('thumb_mcp', 'revolute', 'thumb_metacarpal', 'thumb_proximal', xyz=(0.0, 0.0, -thumb.metacarpal),
                     axis=_FLEXION_AXIS, limit=_finger_limit(dims, 0.0, 1.0)),
        _phalanx(writer, 'thumb_proximal', thumb.proximal, thumb.radius, dims.thumb_proximal_mass),
    )
    _phalanx_pad(writer, dims, 'thumb_proximal', thumb.proximal, thumb.radius)
    # The distal phalanx stops at the tip sphere's centre, so the sphere is what touches at the tip.
    tip_offset = thumb.distal - thumb.radius - dims.tip_sensor_margin
    writer.add(
        writer.joint('thumb_ip', 'revolute', 'thumb_proximal', 'thumb_distal', xyz=(0.0, 0.0, -thumb.proximal),
                     axis=_FLEXION_AXIS, limit=_finger_limit(dims, 0.0, 1.3)),
        _phalanx(writer, 'thumb_distal', tip_offset, thumb.radius, dims.thumb_distal_mass),
    )
    _tip_sensor(writer, dims, 'thumb', 'thumb_distal', tip_offset, thumb.radius)


def _finger(writer, dims, finger):
    f = finger.name
    writer.comment(f'{f.capitalize()} finger: MCP ab/adduction (+ toward the thumb) and three flexion joints.')
    mcp = (0.0, finger.mcp_y, finger.mcp_recess - dims.palm_length)
    writer.add(
        writer.joint(f'{f}_abduction', 'revolute', 'palm', f'{f}_knuckle', xyz=mcp,
                     axis=(1.0, 0.0, 0.0), limit=_finger_limit(dims, -0.35, 0.35)),
        writer.link(f'{f}_knuckle', dims.knuckle_mass, _sphere_inertia(dims.knuckle_mass, finger.radius)),
        writer.joint(f'{f}_mcp', 'revolute', f'{f}_knuckle', f'{f}_proximal', axis=_FLEXION_AXIS,
                     limit=_finger_limit(dims, -0.2, 1.6)),
        _phalanx(writer, f'{f}_proximal', finger.proximal, finger.radius, dims.proximal_mass),
    )
    _phalanx_pad(writer, dims, f'{f}_proximal', finger.proximal, finger.radius)
    writer.add(
        writer.joint(f'{f}_pip', 'revolute', f'{f}_proximal', f'{f}_middle', xyz=(0.0, 0.0, -finger.proximal),
                     axis=_FLEXION_AXIS, limit=_finger_limit(dims, 0.0, 1.75)),
        _phalanx(writer, f'{f}_middle', finger.middle, finger.radius, dims.middle_mass),
    )
    _phalanx_pad(writer, dims, f'{f}_middle', finger.middle, finger.radius)
    tip_offset = finger.distal - finger.radius - dims.tip_sensor_margin
    writer.add(
        writer.joint(f'{f}_dip', 'revolute', f'{f}_middle', f'{f}_distal', xyz=(0.0, 0.0, -finger.middle),
                     axis=_FLEXION_AXIS, limit=_finger_limit(dims, 0.0, 1.4)),
        _phalanx(writer, f'{f}_distal', tip_offset, finger.radius, dims.distal_mass),
    )
    _tip_sensor(writer, dims, f, f'{f}_distal', tip_offset, finger.radius)


SKIN_ELEMENT = 'tactile_skin'


def skinned_links(dims=HandDimensions()):
    """The links that carry a tactile skin: the palm, then per finger (thumb to little) its phalanges."""
    if not dims.tactile_skin:
        return []
    thumb = ['thumb_metacarpal', 'thumb_proximal', 'thumb_distal']
    return ['palm'] + thumb + [f'{f.name}_{phalanx}' for f in dims.fingers
                               for phalanx in ('proximal', 'middle', 'distal')]


def build_urdf(dims=HandDimensions()):
    """Return the URDF text of the hand described by ``dims``."""
    writer = _UrdfWriter('tactex_hand')
    for name, rgba in _COLOURS.items():
        writer.material(name, rgba)
    _arm(writer, dims)
    _palm(writer, dims)
    _thumb(writer, dims)
    for finger in dims.fingers:
        _finger(writer, dims, finger)
    if dims.tactile_skin:
        writer.comment('Tactile skins: the surfaces of these links are sensed too (tactex sensor model).')
        writer.add(*(ET.Element(SKIN_ELEMENT, link=link) for link in skinned_links(dims)))
    return writer.text()


def default_urdf_path(skin=False):
    """Path of the packaged, generated hand URDF (``skin``: the variant with tactile skins)."""
    return str(pathlib.Path(__file__).resolve().parent / 'urdf' / (SKIN_URDF_FILE_NAME if skin else URDF_FILE_NAME))


def main():
    """Regenerate the packaged URDFs from the default dimensions, without and with skins."""
    for skin in (False, True):
        path = pathlib.Path(default_urdf_path(skin))
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(build_urdf(HandDimensions(tactile_skin=skin)))
        print(f'wrote {path}')


if __name__ == '__main__':
    main()
