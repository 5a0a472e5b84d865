"""The command line's argument types and pre-run checks refuse bad input with a message naming it."""

import argparse
import json
import socket

import pytest
import yaml

from tactex_bringup import arguments
from tactex_bringup.bag_io import SCENE_KEYS, read_summary


def test_namespaces_are_validated_and_made_absolute():
    assert arguments.namespace('tactex') == '/tactex' and arguments.namespace('/a/b') == '/a/b'
    for bad in ('bad ns', '/a//b', '/9x'):
        with pytest.raises(argparse.ArgumentTypeError, match='is not a ROS namespace'):
            arguments.namespace(bad)


def test_numbers_out_of_range_are_refused():
    assert arguments.port('8765') == 8765 and arguments.seed('0') == 0 and arguments.positive_int('3') == 3
    assert arguments.sim_time('1e6') == 1e6
    for check, bad in ((arguments.port, '0'), (arguments.port, '70000'), (arguments.seed, '-1'),
                       (arguments.positive_int, '0'), (arguments.positive, 'nan'), (arguments.positive, '-2'),
                       (arguments.sim_time, '0'), (arguments.sim_time, '1e300')):
        with pytest.raises(argparse.ArgumentTypeError):
            check(bad)


def test_a_taken_port_is_named_before_a_run():
    with socket.socket() as server:
        server.bind(('127.0.0.1', 0))
        server.listen()
        port = server.getsockname()[1]
        with pytest.raises(ValueError, match=f'--foxglove {port}'):
            arguments.require_free_port(port, '--foxglove')


def test_an_output_file_must_be_able_to_exist(tmp_path):
    arguments.require_output_file(tmp_path / 'new' / 'deeper' / 'summary.json', '--summary')  # made at the end
    assert not (tmp_path / 'new').exists()  # nothing is created before the run (the bag may be that directory)
    with pytest.raises(ValueError, match='--summary .*: is a directory'):
        arguments.require_output_file(tmp_path, '--summary')
    (tmp_path / 'file').write_text('')
    with pytest.raises(ValueError, match='is not a directory'):
        arguments.require_output_file(tmp_path / 'file' / 'summary.json', '--summary')
    # a file that exists is written in place: its own permission counts, not its directory's
    arguments.require_output_file('/proc/self/comm', '--json')
    # where no file can be made (a virtual file system: root may write anywhere else)
    for place, existing in (('/proc/summary.json', '/proc'), ('/proc/new/summary.json', '/proc')):
        with pytest.raises(ValueError, match=f'--summary {place}: cannot write in {existing}: '):
            arguments.require_output_file(place, '--summary')


def test_a_report_directory_must_be_able_to_exist(tmp_path):
    arguments.require_output_directory(tmp_path / 'new' / 'report', '--report')
    arguments.require_output_directory(tmp_path, '--report')
    assert not (tmp_path / 'new').exists()
    (tmp_path / 'file').write_text('')
    for taken in (tmp_path / 'file', tmp_path / 'file' / 'report'):
        with pytest.raises(ValueError, match=f'--report {taken}: .*file is not a directory'):
            arguments.require_output_directory(taken, '--report')
    with pytest.raises(ValueError, match='--report /proc/new/report: cannot write in /proc: '):
        arguments.require_output_directory('/proc/new/report', '--report')


def test_a_run_summary_that_is_missing_broken_or_incomplete_is_named(tmp_path):
    with pytest.raises(ValueError, match='has no summary.json'):
        read_summary(tmp_path)
    path = tmp_path / 'summary.json'
    for text, message in (('not json', 'not a run summary'), ('[1, 2]', 'not a run summary'),
                          ('{"object": "box"}', 'lacks object_mesh, object_scale, object_pose')):
        path.write_text(text)
        with pytest.raises(ValueError, match=message):
            read_summary(tmp_path, SCENE_KEYS)
    path.write_text(json.dumps({key: 1 for key in SCENE_KEYS}))
    assert set(read_summary(tmp_path, SCENE_KEYS)) == set(SCENE_KEYS)


def test_domain_ids_outside_what_a_run_may_use_are_refused():
    assert arguments.domain_id('0') == 0 and arguments.domain_id('101') == 101
    for bad in ('-1', '102'):
        with pytest.raises(argparse.ArgumentTypeError, match=f'got {bad}'):
            arguments.domain_id(bad)


@pytest.mark.parametrize('options, named', [
    ({'sim_time': -1.0}, 'sim_time'), ({'sim_time': float('nan')}, 'sim_time'), ({'sim_time': 1e300}, 'sim_time'),
    ({'size': 0.0}, 'size'), ({'size': 3.0}, 'size'),
    ({'seed': 'x'}, 'seed'), ({'seed': 2**31}, 'seed'), ({'strategy': 'foo'}, 'strategy'),
    ({'viewpoints': 5}, 'viewpoints'), ({'namespace': 'tactex'}, 'namespace'), ({'namespace': '/a b'}, 'namespace'),
    ({'discovery_range': 'localhost'}, 'discovery_range'), ({'foxglove_port': 70000}, 'foxglove_port'),
    ({'extra': {'sim': 1}}, 'extra'), ({'domain_id': 150}, 'ROS_DOMAIN_ID'),
    ({'extra': {'field': {'max_speed': None}}}, 'extra'), ({'extra': {'vmc': {'gains': [1, 2.5]}}}, 'extra'),
    ({'extra': {'vmc': {'gains': []}}}, 'extra'), ({'extra': {'sim': {'gravity': {'z': -9.81}}}}, 'extra'),
])
def test_explore_options_refuse_a_bad_value_naming_it_before_any_node_starts(options, named):
    from tactex_bringup.orchestrator import ExploreOptions
    with pytest.raises(ValueError, match=named):
        ExploreOptions(**options)


def test_a_run_refuses_an_object_beyond_a_metre_and_a_bag_it_could_not_write(tmp_path):
    import trimesh
    from tactex_bringup.orchestrator import ExploreOptions, Run
    mesh = tmp_path / 'wall.obj'
    trimesh.creation.box((1.5, 0.1, 0.1)).export(mesh)
    with pytest.raises(ValueError, match='spans 1.5 m, more than the 1 m a run explores'):
        Run(ExploreOptions(object=str(mesh), bag=str(tmp_path / 'bag')))
    with pytest.raises(ValueError, match='bag directory /proc/bag: cannot write in /proc'):
        Run(ExploreOptions(object='box', bag='/proc/bag'))


def test_explore_options_take_numbers_of_any_kind_and_keep_plain_ones():
    import numpy as np

    from tactex_bringup.orchestrator import ExploreOptions
    options = ExploreOptions(object='box', sim_time=np.int64(3), seed=np.int64(2), size=1, domain_id=np.int32(7),
                             viewpoints=np.int8(1), namespace='/', foxglove_port=0,
                             extra={'recognition': {'max_points': np.int64(100)},
                                    'sim': {'object_position': np.array([0.0, 0.0, 0.25]),
                                            'gravity': np.float32(-9.5)}})
    assert (options.sim_time, options.seed, options.size, options.domain_id, options.viewpoints) == (3.0, 2, 1.0, 7, 1)
    assert [type(v) for v in (options.sim_time, options.seed, options.size, options.domain_id)] == \
        [float, int, float, int]
    json.dumps(options.seed)  # the summary's JSON takes it
    assert options.extra == {'recognition': {'max_points': 100}, 'sim': {'object_position': [0.0, 0.0, 0.25],
                                                                         'gravity': -9.5}}
    yaml.safe_dump(options.extra)  # the run's parameter file takes them
    with pytest.raises(ValueError, match='extra'):  # a node the graph does not have
        ExploreOptions(extra={'recogniton': {'max_points': 100}})


def test_a_recorder_that_fails_to_finalise_the_bag_fails_the_run_before_its_summary(monkeypatch, tmp_path):
    from tactex_bringup import orchestrator

    class StoppedRun:  # the graph ran; stopping it, the recorder was killed (code -9)
        def __init__(self, options):
            self.bag_path, self.exit_codes = tmp_path / 'bag', {}

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.exit_codes = {'sim': 0, 'recorder': -9}
            return False

        def start(self):
            pass

        def explore(self, progress):
            return None, 1.0, {}

    monkeypatch.setattr(orchestrator, 'Run', StoppedRun)
    monkeypatch.setattr(orchestrator, 'summarize', lambda run, result, wall, cpu: {})
    summary = tmp_path / 'summary.json'
    with pytest.raises(orchestrator.GraphError, match='recorder exited with code -9 while finalising the bag'):
        orchestrator.run_exploration(orchestrator.ExploreOptions(object='box', summary=str(summary)))
    assert not summary.exists()
