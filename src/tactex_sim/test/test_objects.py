import math
from pathlib import Path

import numpy as np
import pybullet
import pytest
import trimesh

from tactex_sim.objects import BUILTIN_OBJECTS, ObjectError, SceneObject, resolve_object

GENERATED_OBJECTS = tuple(name for name in BUILTIN_OBJECTS if name != 'duck')


@pytest.fixture(scope='module')
def cache_dir(tmp_path_factory) -> str:
    return str(tmp_path_factory.mktemp('objects'))


@pytest.fixture(scope='module')
def physics_client():
    client = pybullet.connect(pybullet.DIRECT)
    yield client
    pybullet.disconnect(client)


def pybullet_aabb(client: int, scene_object: SceneObject) -> np.ndarray:
    """Load the object the way the simulator does and return its (2, 3) world AABB."""
    shape = pybullet.createCollisionShape(
        pybullet.GEOM_MESH,
        fileName=scene_object.mesh_path,
        meshScale=[scene_object.scale] * 3,
        flags=pybullet.GEOM_FORCE_CONCAVE_TRIMESH,
        physicsClientId=client,
    )
    body = pybullet.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=shape,
        basePosition=scene_object.position,
        baseOrientation=scene_object.orientation,
        physicsClientId=client,
    )
    return np.array(pybullet.getAABB(body, physicsClientId=client))


@pytest.mark.parametrize('name', BUILTIN_OBJECTS)
def test_builtin_loads_in_pybullet_where_the_world_mesh_is(name, cache_dir, physics_client):
    scene_object = resolve_object(name, cache_dir=cache_dir)
    assert scene_object.name == name
    assert Path(scene_object.mesh_path).is_absolute()
    np.testing.assert_allclose(
        pybullet_aabb(physics_client, scene_object), scene_object.world_mesh().bounds, atol=1e-3
    )


@pytest.mark.parametrize('name', BUILTIN_OBJECTS)
def test_builtin_is_a_single_watertight_body(name, cache_dir):
    mesh = resolve_object(name, cache_dir=cache_dir).world_mesh()
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.body_count == 1
    assert mesh.volume > 0.0


def test_builtin_natural_sizes(cache_dir):
    def extents(name):
        return resolve_object(name, cache_dir=cache_dir).extents

    np.testing.assert_allclose(extents('box'), (0.10, 0.07, 0.05), atol=1e-9)
    np.testing.assert_allclose(extents('cylinder'), (0.07, 0.07, 0.10), atol=1e-9)
    np.testing.assert_allclose(extents('sphere'), (0.08, 0.08, 0.08), atol=1e-9)
    duck = extents('duck')
    assert max(duck) == pytest.approx(0.10)
    assert duck[2] > duck[1], 'the duck should stand upright on Z'


def test_receiver_is_handset_shaped(cache_dir):
    receiver = resolve_object('receiver', cache_dir=cache_dir)
    length, width, height = receiver.extents
    assert 0.18 <= length <= 0.22
    assert width == pytest.approx(0.055, abs=1e-3)
    assert 0.04 < height < 0.09
    mesh = receiver.world_mesh()
    assert len(mesh.faces) < 5000
    # Cups hang below the handle at both ends: the middle of the underside is open.
    below_handle_middle = np.array([[0.0, 0.0, receiver.position[2] - height / 2.0 + 0.005]])
    assert not mesh.contains(below_handle_middle)[0]


@pytest.mark.parametrize('name', ['receiver', 'box', 'duck'])
def test_size_sets_the_largest_extent(name, cache_dir):
    scene_object = resolve_object(name, size=0.2, cache_dir=cache_dir)
    assert max(scene_object.extents) == pytest.approx(0.2)
    assert scene_object.world_mesh().extents.max() == pytest.approx(0.2)


@pytest.mark.parametrize('name', BUILTIN_OBJECTS)
def test_bounding_box_centre_lands_on_center(name, cache_dir):
    center = (0.1, -0.2, 0.3)
    scene_object = resolve_object(name, size=0.15, center=center, cache_dir=cache_dir)
    box_center, _, box_extents = scene_object.bounding_box()
    np.testing.assert_allclose(box_center, center, atol=1e-9)
    np.testing.assert_allclose(box_extents, scene_object.extents, atol=1e-9)


def test_generated_files_are_byte_identical_and_regenerated_when_missing(tmp_path):
    def generated_bytes(directory):
        objects = [resolve_object(name, cache_dir=str(directory)) for name in GENERATED_OBJECTS]
        return [Path(scene_object.mesh_path).read_bytes() for scene_object in objects]

    first = generated_bytes(tmp_path / 'first')
    assert generated_bytes(tmp_path / 'second') == first
    receiver_path = Path(resolve_object('receiver', cache_dir=str(tmp_path / 'first')).mesh_path)
    receiver_path.unlink()
    assert generated_bytes(tmp_path / 'first') == first


def test_default_cache_dir_follows_xdg(tmp_path, monkeypatch):
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path))
    mesh_path = Path(resolve_object('box').mesh_path)
    assert mesh_path.parent == tmp_path / 'tactex' / 'objects'


def test_nonexistent_path_is_named(tmp_path):
    missing = str(tmp_path / 'nonexistent.obj')
    with pytest.raises(ObjectError, match='not found') as error:
        resolve_object(missing, cache_dir=str(tmp_path))
    assert missing in str(error.value)


@pytest.mark.parametrize('spec', ['teapot', 'mesh.ply'])
def test_unknown_name_or_suffix_is_named(spec, tmp_path):
    (tmp_path / 'mesh.ply').write_text('ply\n')
    with pytest.raises(ObjectError) as error:
        resolve_object(str(tmp_path / spec) if '.' in spec else spec, cache_dir=str(tmp_path))
    assert spec in str(error.value)
    assert '\n' not in str(error.value)


@pytest.mark.parametrize('size', [0.0, -0.1, math.nan, math.inf, 'large'])
def test_bad_size_is_named(size, cache_dir):
    with pytest.raises(ObjectError, match='size') as error:
        resolve_object('box', size=size, cache_dir=cache_dir)
    assert repr(size) in str(error.value)


@pytest.mark.parametrize('content', ['hello world\n', 'v 0 0 0\nv 1 0 0\nv 0 1 0\n', ''])
def test_unreadable_or_empty_mesh_is_named(content, tmp_path):
    path = tmp_path / 'broken.obj'
    path.write_text(content)
    with pytest.raises(ObjectError) as error:
        resolve_object(str(path), cache_dir=str(tmp_path))
    assert str(path) in str(error.value)


@pytest.mark.parametrize('file_name', ['part.stl', 'part_ascii.stl', 'PART.OBJ'])
def test_mesh_files_load_with_their_units_scaled(file_name, tmp_path, physics_client):
    # A 100 x 70 x 50 box in millimetres, off the origin.
    mesh = trimesh.creation.box(extents=(100.0, 70.0, 50.0))
    mesh.apply_translation((500.0, -20.0, 10.0))
    path = tmp_path / file_name
    file_type = 'stl_ascii' if 'ascii' in file_name else Path(file_name).suffix.lower()[1:]
    mesh.export(str(path), file_type=file_type)

    center = (0.0, 0.1, 0.2)
    scene_object = resolve_object(
        str(path), size=0.1, center=center, cache_dir=str(tmp_path / 'cache')
    )
    assert scene_object.name == Path(file_name).stem
    assert scene_object.scale == pytest.approx(0.001)
    np.testing.assert_allclose(scene_object.extents, (0.1, 0.07, 0.05), atol=1e-9)
    expected_bounds = np.array(center) + np.array([[-0.05, -0.035, -0.025], [0.05, 0.035, 0.025]])
    np.testing.assert_allclose(scene_object.world_mesh().bounds, expected_bounds, atol=1e-9)
    np.testing.assert_allclose(
        pybullet_aabb(physics_client, scene_object), expected_bounds, atol=1e-3
    )


def test_natural_size_of_a_file_keeps_scale_one(tmp_path):
    path = tmp_path / 'small.obj'
    trimesh.creation.box(extents=(0.03, 0.02, 0.01)).export(str(path))
    scene_object = resolve_object(str(path), cache_dir=str(tmp_path))
    assert scene_object.scale == 1.0
    assert scene_object.mesh_path == str(path)
    np.testing.assert_allclose(scene_object.extents, (0.03, 0.02, 0.01), atol=1e-9)
