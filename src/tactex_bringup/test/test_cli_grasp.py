"""The grasp sub-commands: argument wiring, input errors and the trial perturbations."""

import argparse
import math

import pytest
from rich.console import Console

from tactex_bringup import cli_grasp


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
    import numpy as np
    from tactex_bringup import bag_io
    monkeypatch.setattr(bag_io, 'read_summary', lambda bag, keys: {})
    monkeypatch.setattr(cli_grasp, 'final_point_set', lambda bag: (np.zeros((0, 3)), np.zeros((0, 3))))
    assert cli_grasp.grasp_test_command(_parse(['grasp-test', str(tmp_path)]), Console(file=None, width=200)) == 2
    error = capsys.readouterr().err
    assert str(tmp_path) in error and 'holds 0 points; at least 10 are needed' in error
