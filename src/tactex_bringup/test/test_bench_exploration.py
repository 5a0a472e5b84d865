"""The exploration benchmark's plumbing (no explorations run here)."""

import json
from pathlib import Path
import subprocess

import pytest
import yaml

from tactex_bringup import bench_exploration
from tactex_bringup.cli import main
from tactex_bringup.orchestrator import default_params_file


def test_a_variant_benchmark_passes_its_parameters_and_hand_to_every_run(tmp_path, monkeypatch):
    commands = []

    class NoGraph:
        """ChildCommands that records each command and fails it."""

        def run(self, command):
            commands.append(command)
            return subprocess.CompletedProcess(command, 1, None, 'no graph here')

    monkeypatch.setattr(bench_exploration, 'ChildCommands', NoGraph)
    params = tmp_path / 'variant.yaml'
    entry = bench_exploration.run_one('receiver', 'dpf', 3, 1.0, tmp_path, params, skin=False)
    assert entry == {'object': 'receiver', 'strategy': 'dpf', 'seed': 3, 'error': 'no graph here'}
    command = commands[0]
    assert command[command.index('--params-file') + 1] == str(params) and '--no-skin' in command
    bench_exploration.run_one('receiver', 'dpf', 3, 1.0, tmp_path)
    assert '--no-skin' not in commands[1] and '--params-file' not in commands[1]
    # a mesh file's runs land in the runs directory under the mesh's name, the name its summary will give it
    entry = bench_exploration.run_one('/data/meshes/mybox.obj', 'dpf', 3, 1.0, tmp_path)
    bag = Path(commands[2][commands[2].index('--bag') + 1])
    assert bag == tmp_path / 'mybox-dpf-seed3' and entry['object'] == 'mybox'


def test_the_markdown_names_the_variant(tmp_path):
    solo = ('receiver', 1, {'strict': 2.0, 'pipelined': 3.0}, {'strict': {'sim': 6.0, 'field': 4.25}, 'pipelined': {}})
    bench_exploration.write_markdown(tmp_path / 'a.md', {}, {}, 180.0, [1], 2, solo,
                                     variant=bench_exploration._variant('v.yaml', False))
    bench_exploration.write_markdown(tmp_path / 'b.md', {}, {}, 180.0, [1], 2, solo, physics={
        'steps': 1500, 'physics_ms_per_step': 5.0, 'real_time_factor': 8.0, 'max_state_error': 0.0})
    assert 'Variant: parameters v.yaml, the hand without skins.' in (tmp_path / 'a.md').read_text()
    assert 'Variant' not in (tmp_path / 'b.md').read_text()
    assert 'CPU ms per control step: sim 6.0, field 4.2' in (tmp_path / 'b.md').read_text()  # heaviest first
    assert '5.00 ms per control step, real-time factor 8.00' in (tmp_path / 'b.md').read_text()
    assert 'physics alone' not in (tmp_path / 'a.md').read_text()


def test_a_missing_or_foreign_parameter_file_is_refused_before_any_run(tmp_path, capsys):
    missing, foreign, broken = tmp_path / 'nope.yaml', tmp_path / 'foreign.yaml', tmp_path / 'broken.yaml'
    foreign.write_text('/**/sim:\n  ros__parameters: {}\n')
    broken.write_text('{unclosed: [\n')
    for path in (missing, foreign, broken):
        assert main(['bench', 'exploration', '--params-file', str(path)]) == 2
        assert str(path) in capsys.readouterr().err


def test_bench_rtf_passes_its_repeats_on_and_refuses_a_count_below_one(tmp_path, monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(bench_exploration, 'run_real_time_benchmark',
                        lambda *args, **kwargs: calls.append(kwargs) or {})
    assert main(['bench', 'rtf', '--repeats', '5', '--out', str(tmp_path)]) == 0
    assert calls[0]['repeats'] == 5
    with pytest.raises(SystemExit) as refused:
        main(['bench', 'rtf', '--repeats', '0', '--out', str(tmp_path)])
    assert refused.value.code == 2 and '--repeats' in capsys.readouterr().err and len(calls) == 1


def test_the_solo_runs_set_the_lockstep_themselves_whatever_the_parameter_file_says(tmp_path, monkeypatch):
    seen = {}

    def fake_run_one(object_name, strategy, seed, sim_time, runs_dir, params_file, tag, skin):
        seen[tag] = yaml.safe_load(params_file.read_text())['/**/sim']['ros__parameters']['pipelined']
        return {'real_time_factor': 4.0 if seen[tag] else 3.0, 'cpu_ms_per_step': {'sim': 5.0 if seen[tag] else 6.0}}

    monkeypatch.setattr(bench_exploration, 'run_one', fake_run_one)
    variant = tmp_path / 'pipelined.yaml'
    params = yaml.safe_load(default_params_file().read_text())
    params['/**/sim']['ros__parameters']['pipelined'] = True
    variant.write_text(yaml.safe_dump(params))
    factors, cpu = bench_exploration.solo_real_time_factors(tmp_path, 'receiver', 1, params_file=variant)
    assert seen == {'-solo-strict': False, '-solo-pipelined': True}
    assert factors == {'strict': 3.0, 'pipelined': 4.0}
    assert cpu == {'strict': {'sim': 6.0}, 'pipelined': {'sim': 5.0}}


def test_a_run_that_never_reaches_95_percent_counts_as_the_latest_in_the_t95_median():
    def run(seed, t_95):
        return {'object': 'box', 'strategy': 'dpf', 'seed': seed, 'coverage_5mm': 0.9, 'coverage_10mm': 1.0,
                'coverage_5mm_at_60s': 0.5, 'density_cv': 0.2, 'reconfigurations': {'small': 1, 'large': 0},
                'real_time_factor': 3.0, 'contacts': 100, 't_min_s': 2.0, 't_95_s': t_95,
                'efficiency': None if t_95 is None else 2.0 / t_95}
    table, _ = bench_exploration.aggregate([run(1, 100.0), run(2, 140.0), run(3, None)], ['dpf'], ['box'])
    assert table['box/dpf']['t_95_s'] == 140.0 and table['box/dpf']['efficiency'] == 2.0 / 140.0
    table, _ = bench_exploration.aggregate([run(1, 100.0), run(2, None), run(3, None)], ['dpf'], ['box'])
    assert table['box/dpf']['t_95_s'] is None and table['box/dpf']['efficiency'] is None


def test_the_real_time_benchmark_writes_the_medians_of_its_repeats_and_each_repeat(tmp_path, monkeypatch):
    # The machine's speed drifts from repeat to repeat: ratios per repeat 1.5 / 1.5 / 4.0 (median 1.5), where
    # the ratio of the medians would be 4.0 / 2.0.
    pipelined_factors, strict_factors = iter([3.0, 6.0, 4.0]), iter([2.0, 4.0, 1.0])

    def fake_run_one(object_name, strategy, seed, sim_time, runs_dir, params_file, tag, skin):
        pipelined = yaml.safe_load(params_file.read_text())['/**/sim']['ros__parameters']['pipelined']
        return {'real_time_factor': next(pipelined_factors if pipelined else strict_factors),
                'cpu_ms_per_step': {'sim': 6.0}}

    replayed = []
    monkeypatch.setattr(bench_exploration, 'run_one', fake_run_one)
    monkeypatch.setattr(bench_exploration, 'physics_baseline', lambda bag: replayed.append(bag) or {
        'steps': 1500, 'physics_ms_per_step': 5.0, 'real_time_factor': 8.0, 'max_state_error': 0.0})
    ratios = bench_exploration.run_real_time_benchmark(tmp_path / 'results', 'receiver', 2, log=lambda *_: None,
                                                       repeats=3)
    assert replayed == [tmp_path / 'runs' / 'receiver-dpf+refine-seed2-solo-pipelined'] * 3
    assert ratios == {'real-time factor alone, pipelined / strict lockstep': 1.5,
                      'real-time factor alone, pipelined / physics alone': 4.0 / 8.0}
    saved = json.loads((tmp_path / 'results' / 'real_time.json').read_text())
    assert saved['solo_real_time_factor'] == {'strict': 2.0, 'pipelined': 4.0} and saved['ratios'] == ratios
    assert [r['solo_real_time_factor']['pipelined'] for r in saved['each_repeat']] == [3.0, 6.0, 4.0]
    text = (tmp_path / 'results' / 'real_time.md').read_text()
    assert '5.00 ms per control step, real-time factor 8.00' in text and 'pipelined / physics alone: 0.500' in text
    assert '3 repeats in a row' in text and '- 2: strict 4.00, pipelined 6.00' in text


def test_the_median_of_repeats_skips_a_repeat_without_a_figure():
    repeats = [({'strict': 2.0, 'pipelined': 3.0}, {'strict': {'sim': 6.0}, 'pipelined': {'sim': 5.0}}, None,
                {'real-time factor alone, pipelined / strict lockstep': 1.5}),
               ({'strict': None, 'pipelined': 5.0}, {'strict': {}, 'pipelined': {'sim': 7.0}},
                {'steps': 1500, 'physics_ms_per_step': 4.0, 'real_time_factor': 10.0, 'max_state_error': 0.0}, {}),
               ({'strict': None, 'pipelined': 4.5}, {'strict': {}, 'pipelined': {'sim': 6.5}},
                {'steps': 1500, 'physics_ms_per_step': 6.0, 'real_time_factor': 40.0 / 6.0, 'max_state_error': 1e-3},
                {})]
    solo, cpu, physics, ratios = bench_exploration.median_of_repeats(repeats)
    assert solo == {'strict': 2.0, 'pipelined': 4.5}
    assert cpu == {'strict': {'sim': 6.0}, 'pipelined': {'sim': 6.5}}
    assert physics == {'steps': 1500, 'physics_ms_per_step': 5.0, 'real_time_factor': 8.0, 'max_state_error': 1e-3}
    assert ratios == {'real-time factor alone, pipelined / strict lockstep': 1.5}
