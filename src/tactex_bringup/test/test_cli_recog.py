"""`tactex recog learn`, `tactex recognize` and `tactex analyze` on small synthetic bags."""

import argparse
import contextlib
import io
import json
import shutil

import numpy as np
import pytest
import trimesh
from rich.console import Console

from tactex_bringup.bag_io import BagWriter, build_typestore, require_final_cloud
from tactex_bringup.cli_recog import register
from tactex_common.conversions import CLOUD_DTYPE

CLOUD = 'sensor_msgs/msg/PointCloud2'
SHAPES = {'sphere': lambda: trimesh.creation.icosphere(subdivisions=4, radius=0.04),
          'cylinder': lambda: trimesh.creation.cylinder(radius=0.035, height=0.10, sections=64)}


def _write_bag(path, label, seed, count=300):
    """A bag whose contact_cloud grows to ``count`` samples of ``label`` (outward normals)."""
    typestore = build_typestore()
    types = typestore.types
    mesh = SHAPES[label]()
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    data = np.zeros(count, dtype=CLOUD_DTYPE)
    data['x'], data['y'], data['z'] = points.T
    data['normal_x'], data['normal_y'], data['normal_z'] = mesh.face_normals[faces].T
    datatypes = {'<f4': 7, '<f8': 8, '<u4': 6}  # PointField FLOAT32, FLOAT64, UINT32
    fields = [types['sensor_msgs/msg/PointField'](name=name, offset=CLOUD_DTYPE.fields[name][1],
                                                  datatype=datatypes[CLOUD_DTYPE.fields[name][0].str],
                                                  count=1) for name in CLOUD_DTYPE.names]
    with BagWriter(path, typestore) as writer:
        writer.add_topic('/tactex/contact_cloud', CLOUD)
        for step, size in enumerate((count // 2, count)):
            header = types['std_msgs/msg/Header'](stamp=types['builtin_interfaces/msg/Time'](sec=step, nanosec=0),
                                                  frame_id='world')
            message = types[CLOUD](header=header, height=1, width=size, fields=fields, is_bigendian=False,
                                   point_step=CLOUD_DTYPE.itemsize, row_step=CLOUD_DTYPE.itemsize * size,
                                   data=np.frombuffer(data[:size].tobytes(), dtype=np.uint8), is_dense=True)
            writer.write('/tactex/contact_cloud', step * 10**9, typestore.serialize_cdr(message, CLOUD))
    (path / 'summary.json').write_text(json.dumps({'object': label}))
    return path, points


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp('bags')
    return {(label, seed): _write_bag(root / f'{label}-{seed}', label, seed)[0]
            for label in SHAPES for seed in (1, 2, 3)}


def _run(argv):
    """(exit code, its console's text: the results, its stderr: the errors)."""
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(argv)
    console, errors = Console(record=True, width=200), io.StringIO()
    with contextlib.redirect_stderr(errors):
        code = args.handler(args, console)
    return code, console.export_text(), errors.getvalue()


def test_the_final_point_set_has_outward_normals(bags):
    points, normals, _, _ = require_final_cloud(bags[('sphere', 1)])
    assert len(points) == 300
    assert np.all(np.sum(points * normals, axis=1) > 0)


def test_learn_then_recognize(bags, tmp_path):
    db = tmp_path / 'db.json'
    code, text, _ = _run(['recog', 'learn', *(str(bags[(l, s)]) for l in SHAPES for s in (1, 2)), '--db', str(db)])
    assert code == 0, text
    assert '4 entries' in text
    answer = tmp_path / 'answer.json'
    for label in SHAPES:
        code, text, _ = _run(['recognize', str(bags[(label, 3)]), '--db', str(db), '--json', str(answer)])
        assert code == 0, text
        result = json.loads(answer.read_text())
        assert result['label'] == label and 0.5 < result['confidence'] <= 1.0
        assert [a['label'] for a in result['alternatives']] == [l for l in SHAPES if l != label]


def test_analyze_writes_a_report(bags, tmp_path):
    code, text, _ = _run(['analyze', str(bags[('sphere', 1)]), '--report', str(tmp_path / 'report')])
    assert code == 0, text
    figures = json.loads((tmp_path / 'report' / 'analysis.json').read_text())
    np.testing.assert_allclose(figures['superquadric']['sizes_m'], 0.04, atol=0.002)
    assert (tmp_path / 'report' / 'analysis.png').stat().st_size > 10000


def test_input_errors_name_the_input_and_exit_2(bags, tmp_path):
    code, results, text = _run(['recognize', str(tmp_path / 'nope'), '--db', str(tmp_path / 'db.json')])
    assert code == 2 and 'db.json' in text and not results  # on stderr, not among the results
    (tmp_path / 'bad.json').write_text('[1, 2]')
    code, _, text = _run(['recognize', str(bags[('sphere', 1)]), '--db', str(tmp_path / 'bad.json')])
    assert code == 2 and 'bad.json' in text and len(text.strip().splitlines()) == 1
    code, _, text = _run(['recog', 'learn', str(tmp_path / 'missing-bag'), '--db', str(tmp_path / 'new.json')])
    assert code == 2 and 'missing-bag' in text
    code, _, text = _run(['analyze', str(tmp_path / 'missing-bag'), '--report', str(tmp_path / 'r')])
    assert code == 2 and 'missing-bag' in text


@pytest.fixture(scope='module')
def database(bags, tmp_path_factory):
    db = tmp_path_factory.mktemp('db') / 'db.json'
    code, text, _ = _run(['recog', 'learn', str(bags[('sphere', 1)]), str(bags[('cylinder', 1)]), '--db', str(db)])
    assert code == 0, text
    return db


def _damaged_copy(bag, tmp_path):
    """The bag with 10-50 % of its .mcap file overwritten: the chunk of its contact_cloud no longer decodes."""
    copy = tmp_path / 'damaged'
    shutil.copytree(bag, copy)
    mcap = next(copy.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    data[len(data) // 10:len(data) // 2] = b'\x8a' * (len(data) // 2 - len(data) // 10)
    mcap.write_bytes(bytes(data))
    return copy


def test_a_damaged_bag_is_one_line_and_exit_2_in_every_command(bags, database, tmp_path):
    damaged = _damaged_copy(bags[('sphere', 2)], tmp_path)
    broken = tmp_path / 'broken'  # a metadata.yaml that is not YAML: rosbags' error spans several lines
    shutil.copytree(bags[('sphere', 2)], broken)
    (broken / 'metadata.yaml').write_text('rosbag2_bagfile_information:\n  version: [9\n  foo: : bar\n')
    for bag in (damaged, broken):
        for argv in (['recognize', str(bag), '--db', str(database)],
                     ['recog', 'learn', str(bag), '--db', str(tmp_path / 'new.json')],
                     ['analyze', str(bag), '--report', str(tmp_path / 'report')]):
            code, _, errors = _run(argv)
            lines = errors.strip().splitlines()
            assert code == 2 and len(lines) == 1 and f'bag {bag} is not readable' in lines[0], (argv, errors)


def test_output_paths_are_checked_before_any_bag_is_read(bags, database, tmp_path):
    (tmp_path / 'file').write_text('')
    missing = str(tmp_path / 'missing-bag')  # read first, it would be the error named
    for argv, option in ((['recog', 'learn', missing, '--db', str(tmp_path / 'file' / 'db.json')], '--db'),
                         (['recognize', missing, '--db', str(database), '--json', str(tmp_path)], '--json'),
                         (['analyze', missing, '--report', str(tmp_path / 'file')], '--report')):
        code, results, errors = _run(argv)
        assert code == 2 and errors.startswith(f'tactex: error: {option} ') and not results, (argv, errors)


def test_missing_output_directories_are_made(bags, database, tmp_path):
    db, answer = tmp_path / 'new' / 'db.json', tmp_path / 'answers' / 'answer.json'
    assert _run(['recog', 'learn', str(bags[('sphere', 1)]), '--db', str(db)])[0] == 0
    assert _run(['recognize', str(bags[('sphere', 3)]), '--db', str(database), '--json', str(answer)])[0] == 0
    assert json.loads(db.read_text())['entries'] and json.loads(answer.read_text())['label'] == 'sphere'


@pytest.mark.parametrize('change, named', [
    ({'object_pose': {'position': [0.0, 0.0, 0.25]}}, 'object_pose lacks orientation_xyzw'),
    ({'sim_time_s': 'long'}, "sim_time_s must be a positive number of seconds, got 'long'"),
])
def test_analyze_names_a_malformed_summary_and_leaves_the_scene_out(bags, tmp_path, change, named):
    bag = tmp_path / 'bag'
    shutil.copytree(bags[('sphere', 1)], bag)
    mesh = tmp_path / 'sphere.obj'
    SHAPES['sphere']().export(mesh)
    summary = {'object': 'sphere', 'object_mesh': str(mesh), 'object_scale': 1.0, 'sim_time_s': 60.0,
               'strategy': 'dpf', 'object_pose': {'position': [0.0, 0.0, 0.25], 'orientation_xyzw': [0, 0, 0, 1]}}
    (bag / 'summary.json').write_text(json.dumps({**summary, **change}))
    code, text, errors = _run(['analyze', str(bag), '--report', str(tmp_path / 'report')])
    assert code == 0, errors
    assert f'no scene and coverage curve: {bag / "summary.json"}: {named}' in text
    assert (tmp_path / 'report' / 'analysis.png').is_file() and not (tmp_path / 'report' / 'exploration.png').exists()


def test_learn_names_a_malformed_summary_instead_of_taking_the_bag_name_for_the_label(bags, tmp_path):
    bag = tmp_path / 'sphere-bag'
    shutil.copytree(bags[('sphere', 1)], bag)
    for text in ('{"object": ', '{"strategy": "dpf"}'):
        (bag / 'summary.json').write_text(text)
        code, _, errors = _run(['recog', 'learn', str(bag), '--db', str(tmp_path / 'db.json')])
        assert code == 2 and str(bag / 'summary.json') in errors and not (tmp_path / 'db.json').exists(), errors
    (bag / 'summary.json').unlink()  # no summary at all: the bag's name is the label
    assert _run(['recog', 'learn', str(bag), '--db', str(tmp_path / 'db.json')])[0] == 0
    assert [entry['label'] for entry in json.loads((tmp_path / 'db.json').read_text())['entries']] == ['sphere-bag']
