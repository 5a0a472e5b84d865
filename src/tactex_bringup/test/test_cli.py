"""The ``tactex`` entry point: what Ctrl-C says, and the README's synopsis of every sub-command."""

import argparse
import os
from pathlib import Path
import re
import signal
import time

import pytest

from tactex_bringup import cli, replay

README = Path(__file__).resolve().parents[3] / 'README.md'


def _interrupted(*args, **kwargs):
    raise KeyboardInterrupt


@pytest.mark.parametrize('argv, module, function, message', [
    (['explore'], cli, '_explore', 'tactex: interrupted; the graph was stopped and the bag finalised'),
    (['bench', 'rtf'], cli, '_bench_real_time', 'tactex: interrupted'),  # no graph of its own to speak of
    (['replay', 'some/bag'], replay, 'replay_bag', 'tactex: interrupted'),
])
def test_ctrl_c_says_what_was_stopped_and_exits_130(monkeypatch, capsys, argv, module, function, message):
    monkeypatch.setattr(module, function, _interrupted)
    assert cli.main(argv) == 130
    assert capsys.readouterr().err.splitlines() == [message]


def test_sigterm_goes_ctrl_c_s_way_and_exits_143(monkeypatch, capsys):
    def terminated_meanwhile(*args):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5.0)  # the KeyboardInterrupt ends it
        raise AssertionError('SIGTERM did not interrupt the command')

    monkeypatch.setattr(cli, '_explore', terminated_meanwhile)
    previous = signal.getsignal(signal.SIGTERM)
    assert cli.main(['explore']) == 143
    assert capsys.readouterr().err.splitlines() == ['tactex: terminated; the graph was stopped and the bag finalised']
    assert signal.getsignal(signal.SIGTERM) is previous


def _parsers(parser, words=()):
    """{'grasp-test': parser, 'bench rtf': parser, ...}: the parser of every sub-command."""
    commands = [action for action in parser._actions if isinstance(action, argparse._SubParsersAction)]
    if not commands:
        return {' '.join(words): parser}
    found = {}
    for word, sub in commands[0].choices.items():
        found.update(_parsers(sub, (*words, word)))
    return found


def _synopsis():
    """{command: its synopsis text} from the code block of the README's CLI section (continuation lines joined)."""
    block = README.read_text(encoding='utf-8').split('\n## CLI\n', 1)[1].split('```')[1]
    synopses = {}
    for line in block.splitlines():
        text = line.split('#', 1)[0]
        if text.startswith('tactex '):
            words = text.split()[1:]
            command = ' '.join(word for word in words[:2] if re.fullmatch(r'[a-z][a-z-]*', word))
            synopses[command] = text
        elif text.strip():
            synopses[command] += text
    return synopses


def test_the_readme_synopsis_shows_every_option_of_every_command_and_no_other():
    synopses, parsers = _synopsis(), _parsers(cli.build_parser())
    assert set(synopses) == set(parsers)
    for command, parser in parsers.items():
        shown = set(re.findall(r'--[a-z][a-z-]*', synopses[command]))
        actions = [action for action in parser._actions if action.option_strings and action.dest != 'help']
        missing = [action.option_strings[0] for action in actions if not shown & set(action.option_strings)]
        unknown = shown - {option for action in actions for option in action.option_strings}
        assert not missing and not unknown, (command, missing, unknown)
        # an option inside another's brackets reads as usable only with it (--namespace is not --live's)
        assert not re.search(r'\[--[^\]]*\[--', synopses[command]), command
