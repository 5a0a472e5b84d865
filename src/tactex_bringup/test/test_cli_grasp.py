"""The grasp sub-commands: argument wiring, input errors and the trial perturbations."""

import argparse
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from rich.console import Console

from tactex_bringup import bag_io, cli_grasp


def _parse(argv):
    parser = argparse.ArgumentParser()
    cli_grasp.register(parser.add_subparsers(dest='command', required=True))
    return parser.parse_args(argv)


def test_register_adds_both_commands_with_handlers():
    args = _parse(['grasps', 'some/bag', '--top', '3', '--json', 'x.json'])
    assert args.handler is cli_grasp.grasps_command and args.top == 3 and not args.live
    args = _parse(['grasp-test', 'some/bag', '--trials', '4'])
    assert args.handler is cli_grasp.grasp_test_command and args.trials == 4 and not args.no_fixture
    assert _parse(['grasp-test', 'some/bag', '--no-fixture']).no_fixture


def test_grasps_takes_a_resend_period_and_refuses_non_positive_times(capsys):
    args = _parse(['grasps', 'some/bag', '--resend-period', '2.5', '--timeout', '20'])
    assert args.resend_period == 2.5 and args.timeout == 20.0
    assert _parse(['grasps', 'some/bag']).resend_period == 10.0
    for option in ('--resend-period', '--timeout'):
        with pytest.raises(SystemExit) as exit_info:
            _parse(['grasps', 'some/bag', option, '0'])
        assert exit_info.value.code == 2 and option in capsys.readouterr().err


def test_missing_bag_is_one_line_and_exit_2(tmp_path, capsys):
    console = Console(file=None, width=200)
    assert cli_grasp.grasps_command(_parse(['grasps', str(tmp_path / 'nope')]), console) == 2
    assert cli_grasp.grasp_test_command(_parse(['grasp-test', str(tmp_path)]), console) == 2
    output = capsys.readouterr()
    lines = [line for line in output.err.splitlines() if line]  # errors on stderr, nothing on stdout
    assert len(lines) == 2 and str(tmp_path) in lines[0] and str(tmp_path) in lines[1] and not output.out


def test_a_negative_torsional_friction_is_named_and_exit_2(tmp_path, capsys):
    console = Console(file=None, width=200)
    args = _parse(['grasp-test', str(tmp_path), '--torsional-friction', '-0.001'])
    assert cli_grasp.grasp_test_command(args, console) == 2
    assert '--torsional-friction' in capsys.readouterr().err


def test_perturbations_start_at_the_explored_pose_and_stay_small():
    offsets = cli_grasp.perturbations(6, seed=3)
    assert offsets[0] == (0.0, 0.0, 0.0) and len(offsets) == 6
    assert offsets == cli_grasp.perturbations(6, seed=3)
    assert len(set(offsets)) == 6
    for dx, dy, yaw in offsets:
        assert abs(dx) <= 0.005 and abs(dy) <= 0.005 and abs(yaw) <= math.radians(5.0)


def test_grasp_test_names_a_bag_whose_point_set_is_too_small(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(bag_io, 'read_summary', lambda bag, keys: {})
    monkeypatch.setattr(bag_io, 'require_final_cloud', lambda bag: (np.zeros((0, 3)), np.zeros((0, 3)), None, None))
    assert cli_grasp.grasp_test_command(_parse(['grasp-test', str(tmp_path)]), Console(file=None, width=200)) == 2
    error = capsys.readouterr().err
    assert str(tmp_path) in error and 'holds 0 points; at least 10 are needed' in error


def test_top_is_refused_beyond_the_int32_of_the_request(capsys):
    assert _parse(['grasps', 'some/bag', '--top', str(2**31 - 1)]).top == 2**31 - 1
    for bad in (str(2**31), '3000000000', '0'):
        with pytest.raises(SystemExit) as exit_info:
            _parse(['grasps', 'some/bag', '--top', bad])
        assert exit_info.value.code == 2 and '--top' in capsys.readouterr().err


def test_output_paths_are_checked_before_the_bag_is_read(tmp_path, capsys):
    (tmp_path / 'file').write_text('')
    missing = str(tmp_path / 'missing-bag')  # read first, it would be the error named
    console = Console(file=None, width=200)
    for argv, option in ((['grasps', missing, '--json', str(tmp_path / 'file' / 'g.json')], '--json'),
                         (['grasps', missing, '--report', str(tmp_path / 'file')], '--report'),
                         (['grasp-test', missing, '--json', str(tmp_path)], '--json')):
        args = _parse(argv)
        assert args.handler(args, console) == 2
        assert capsys.readouterr().err.split(': ')[1].startswith(option), argv


def test_grasps_makes_the_missing_directories_of_its_json(tmp_path, monkeypatch):
    monkeypatch.setattr(bag_io, 'require_final_cloud', lambda bag: (np.zeros((20, 3)), np.zeros((20, 3)), None, None))
    monkeypatch.setattr(cli_grasp, 'request_affordances',
                        lambda *args: SimpleNamespace(success=True, message='none found', affordances=[]))
    target = tmp_path / 'new' / 'deeper' / 'g.json'
    args = _parse(['grasps', str(tmp_path), '--json', str(target)])
    assert cli_grasp.grasps_command(args, Console(file=None, width=200)) == 0
    assert json.loads(target.read_text()) == []


@pytest.mark.parametrize('pose, named', [
    ({'position': [0.0, 0.0, 0.25]}, 'object_pose lacks orientation_xyzw'),
    ({'position': [0.0, 0.0], 'orientation_xyzw': [0, 0, 0, 1]}, 'object_pose.position must be 3 finite numbers'),
    ('upright', 'object_pose must be an object'),
])
def test_grasp_test_names_a_malformed_scene_in_the_summary(tmp_path, capsys, monkeypatch, pose, named):
    sphere = np.random.default_rng(0).normal(size=(200, 3))
    sphere /= np.linalg.norm(sphere, axis=1, keepdims=True)
    monkeypatch.setattr(bag_io, 'require_final_cloud', lambda bag: (0.04 * sphere, sphere, None, None))
    (tmp_path / 'summary.json').write_text(json.dumps({'object': 'sphere', 'object_mesh': 'sphere.obj',
                                                       'object_scale': 1.0, 'object_pose': pose}))
    assert cli_grasp.grasp_test_command(_parse(['grasp-test', str(tmp_path)]), Console(file=None, width=200)) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and f'{tmp_path / "summary.json"}: {named}' in lines[0]
