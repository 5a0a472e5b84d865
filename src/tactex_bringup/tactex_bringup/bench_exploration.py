"""Exploration benchmark: strategies × objects × seeds in one invocation, baselines included.

Each run is a real `tactex explore` (its own process graph and ROS domain), ``jobs`` at a time. Metrics are
computed afterwards from each bag's final oriented point set (per-point stamps give the coverage curve):
coverage@5mm against sim time, density homogeneity (coefficient of variation of nearest-neighbour
distances), reconfiguration counts, real-time factor, and the efficiency T_min / T_95 with
T_min = surface area / (5 fingertips × v_max × 2 × 5 mm) the ideal sweep time and T_95 the sim time to 95 %
coverage@5mm. Then one dpf+refine run alone on the machine, strictly in turn with the graph and pipelined (the
default), gives the real-time factor the graph reaches unshared, and the pipelined run's commands replayed through
a bare simulator the bound the physics alone sets (``run_real_time_benchmark`` does only this part).
Results: ``exploration.json``, ``exploration.md`` and PNG plots in the output directory.
"""

import datetime
import json
import os
from pathlib import Path
import shutil
import sys

import numpy as np
from scipy.spatial import cKDTree

from tactex_bringup import evaluation
from tactex_bringup.bag_io import exploration_start, require_final_cloud
from tactex_bringup.processes import ChildCommands, parallel_commands

STRATEGIES = ('dpf+refine', 'dpf', 'random')
OBJECTS = ('receiver', 'box', 'cylinder', 'sphere', 'duck')
FINGERTIPS = 5
SWEEP_WIDTH = 2 * 0.005  # a fingertip covers 5 mm either side of its path


def density_cv(points):
    """Coefficient of variation of the nearest-neighbour distances (0: perfectly even)."""
    if len(points) < 3:
        return float('nan')
    distances, _ = cKDTree(points).query(points, k=2)
    nearest = distances[:, 1]
    return float(np.std(nearest) / np.mean(nearest))


def timed_point_set(bag):
    """(points, stamps relative to the first step) of the bag's last contact_cloud."""
    points, _, stamps, _ = require_final_cloud(bag)
    return points, stamps - exploration_start(bag)


def object_label(object_name):
    """The name a run summary gives the object: a built-in's name, a mesh file's stem."""
    return Path(object_name).stem


def run_one(object_name, strategy, seed, sim_time, runs_dir, params_file=None, tag='', skin=True, commands=None):
    """One exploration (node parameters from ``params_file``, default config; the plain hand unless ``skin``),
    run by ``commands`` (a processes.ChildCommands, a new one by default); returns its summary dict (or an error
    entry)."""
    run_name = f'{object_label(object_name)}-{strategy}-seed{seed}{tag}'
    bag = runs_dir / run_name
    shutil.rmtree(bag, ignore_errors=True)
    summary_path = runs_dir / f'{run_name}.json'
    command = [sys.executable, '-m', 'tactex_bringup.cli', 'explore', '--object', object_name, '--strategy',
               strategy, '--seed', str(seed), '--sim-time', str(sim_time), '--bag', str(bag), '--summary',
               str(summary_path), '--no-progress'] + (['--params-file', str(params_file)] if params_file else []) \
        + ([] if skin else ['--no-skin'])
    result = (commands or ChildCommands()).run(command)
    if result.returncode != 0:
        return {'object': object_label(object_name), 'strategy': strategy, 'seed': seed,
                'error': result.stderr.strip()[-500:]}
    return json.loads(summary_path.read_text())


def analyse(summary, times, v_max):
    """Add the benchmark metrics of one run to its summary."""
    mesh = evaluation.scene_from_summary(summary).world_mesh()
    samples = evaluation.surface_samples(mesh)
    points, stamps = timed_point_set(summary['bag'])
    curve = evaluation.coverage_curve(points, stamps, samples, 0.005, times)
    t_min = mesh.area / (FINGERTIPS * v_max * SWEEP_WIDTH)
    reached = np.nonzero(curve >= 0.95)[0]
    t_95 = float(times[reached[0]]) if len(reached) else None
    return dict(summary, coverage_curve_5mm=[round(float(c), 5) for c in curve], density_cv=density_cv(points),
                t_min_s=round(float(t_min), 3), t_95_s=t_95,
                efficiency=round(t_min / t_95, 4) if t_95 else None,
                coverage_5mm_at_60s=float(evaluation.coverage(points[stamps <= 60.0 + 1e-9], samples, 0.005)))


def _median(values):
    values = [v for v in values if v is not None and v == v]
    return float(np.median(values)) if values else None


def _median_of_reached(values, not_reached):
    """Median over every run, one that never reached 95 % (None) counting as ``not_reached`` (inf for T_95,
    0 for the efficiency); None when the median run did not reach it."""
    if not values:
        return None
    median = float(np.median([not_reached if v is None else v for v in values]))
    return None if np.isinf(median) or median == not_reached else median


def aggregate(runs, strategies, objects):
    """Median figures per object and strategy, plus the acceptance ratios."""
    table = {}
    for obj in objects:
        for strategy in strategies:
            group = [r for r in runs if r['object'] == obj and r['strategy'] == strategy and 'error' not in r]
            if not group:
                continue
            table[f'{obj}/{strategy}'] = {
                'runs': len(group),
                'coverage_5mm': _median([r['coverage_5mm'] for r in group]),
                'coverage_10mm': _median([r['coverage_10mm'] for r in group]),
                'coverage_5mm_at_60s': _median([r['coverage_5mm_at_60s'] for r in group]),
                'density_cv': _median([r['density_cv'] for r in group]),
                'small_reconfigurations': _median([r['reconfigurations']['small'] for r in group]),
                'large_reconfigurations': _median([r['reconfigurations']['large'] for r in group]),
                'real_time_factor': _median([r['real_time_factor'] for r in group]),
                'contacts': _median([r['contacts'] for r in group]),
                't_min_s': _median([r['t_min_s'] for r in group]),
                't_95_s': _median_of_reached([r['t_95_s'] for r in group], np.inf),
                'efficiency': _median_of_reached([r['efficiency'] for r in group], 0.0),
            }
    ratios = {}
    for obj in objects:
        refine, base, rand = (table.get(f'{obj}/{s}') for s in ('dpf+refine', 'dpf', 'random'))
        if refine and rand and rand['coverage_5mm_at_60s']:
            ratios[f'{obj}: coverage@60s dpf+refine / random'] = (refine['coverage_5mm_at_60s']
                                                                  / rand['coverage_5mm_at_60s'])
        if refine and base and base['coverage_5mm_at_60s']:
            ratios[f'{obj}: coverage@60s dpf+refine / dpf'] = (refine['coverage_5mm_at_60s']
                                                               / base['coverage_5mm_at_60s'])
        if refine and base and base['density_cv']:
            ratios[f'{obj}: density CV dpf+refine / dpf'] = refine['density_cv'] / base['density_cv']
    return table, ratios


def _variant(params_file, skin):
    """How the runs differ from the default configuration, in words ('' for none)."""
    parts = ([f'parameters {params_file}'] if params_file else []) + ([] if skin else ['the hand without skins'])
    return ', '.join(parts)


def write_markdown(path, table, ratios, sim_time, seeds, jobs, solo, variant='', physics=None):
    """The result table as markdown; ``solo`` = (object, seed, {'pipelined': RTF, 'strict': RTF}, {'pipelined':
    {node: CPU ms per control step}, 'strict': ...}) of the runs alone on the machine; ``variant`` names what
    differs from the default configuration; ``physics`` the pipelined run's physics_replay result."""
    lines = [f'# Exploration benchmark ({sim_time:g} s sim, seeds {", ".join(map(str, seeds))}; medians)', '',
             *([f'Variant: {variant}.', ''] if variant else []),
             f'RTF: real-time factor with {jobs} explorations at once on {os.cpu_count()} cores.', '',
             '| object / strategy | runs | cov@5mm | cov@10mm | cov@5mm 60 s | density CV | small / large reconf. '
             '| RTF | contacts | T_min [s] | T_95 [s] | T_min/T_95 |', '|' + '---|' * 12]
    for key, row in table.items():
        def fmt(value, digits=3):
            return '—' if value is None else (f'{value:.{digits}f}' if isinstance(value, float) else str(value))
        lines.append(f"| {key} | {row['runs']} | {fmt(row['coverage_5mm'])} | {fmt(row['coverage_10mm'])} | "
                     f"{fmt(row['coverage_5mm_at_60s'])} | {fmt(row['density_cv'])} | "
                     f"{fmt(row['small_reconfigurations'], 0)} / {fmt(row['large_reconfigurations'], 0)} | "
                     f"{fmt(row['real_time_factor'], 2)} | {fmt(row['contacts'], 0)} | {fmt(row['t_min_s'], 1)} | "
                     f"{'not reached' if row['t_95_s'] is None else fmt(row['t_95_s'], 1)} | "
                     f"{fmt(row['efficiency'])} |")
    lines += ['', '## Ratios', ''] + [f'- {k}: {v:.3f}' for k, v in ratios.items()]
    lines += ['', *solo_lines(*solo, physics)]
    Path(path).write_text('\n'.join(lines) + '\n')


def solo_lines(obj, seed, factors, cpu, physics=None):
    """Markdown of the solo runs' real-time factors ({'strict', 'pipelined'}), their CPU ms per control step
    per node, and the physics_replay result of the pipelined one."""
    def cpu_line(label):
        nodes = sorted(cpu.get(label, {}).items(), key=lambda item: -item[1])
        return ', '.join(f'{node} {ms:.1f}' for node, ms in nodes) or '—'
    lines = [f'## Real-time factor of one run alone ({obj}, dpf+refine, seed {seed}, 60 s)', '',
             f"- strictly in turn (sim parameter pipelined: false): {factors['strict']}; CPU ms per control step: "
             f"{cpu_line('strict')}",
             f"- pipelined lockstep (pipelined: true, the default): {factors['pipelined']}; CPU ms per control "
             f"step: {cpu_line('pipelined')}"]
    if physics:
        lines.append(f"- the physics alone (the pipelined run's commands replayed in a bare simulator, max joint "
                     f"state error {physics['max_state_error']:g}): {physics['physics_ms_per_step']:.2f} ms per "
                     f"control step, real-time factor {physics['real_time_factor']:.2f}")
    return lines


def plot(out_dir, runs, table, strategies, objects, times):
    """Coverage curves per object, density CV, reconfigurations and real-time factor."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    for obj in objects:
        figure, axes = plt.subplots(figsize=(6, 4))
        for strategy in strategies:
            curves = [r['coverage_curve_5mm'] for r in runs
                      if r['object'] == obj and r['strategy'] == strategy and 'error' not in r]
            if curves:
                axes.plot(times, np.median(curves, axis=0), label=f'{strategy} (median of {len(curves)})')
        axes.set(xlabel='sim time [s]', ylabel='coverage@5mm', title=obj, ylim=(0, 1))
        axes.legend()
        figure.tight_layout()
        figure.savefig(out_dir / f'exploration_coverage_{obj}.png', dpi=110)
        plt.close(figure)
    keys = list(table)
    for metric, label in (('density_cv', 'density CV (lower is more even)'),
                          ('small_reconfigurations', 'small reconfigurations'),
                          ('large_reconfigurations', 'large reconfigurations'),
                          ('real_time_factor', 'real-time factor')):
        figure, axes = plt.subplots(figsize=(max(6, 0.5 * len(keys)), 4))
        axes.bar(range(len(keys)), [table[k][metric] or 0 for k in keys])
        axes.set_xticks(range(len(keys)), keys, rotation=70, ha='right', fontsize=7)
        axes.set(ylabel=label)
        figure.tight_layout()
        figure.savefig(out_dir / f'exploration_{metric}.png', dpi=110)
        plt.close(figure)


def _params(params_file=None):
    """The node parameters of ``params_file`` (default: the default parameter file) as a dict."""
    import yaml
    from tactex_bringup.orchestrator import default_params_file
    return yaml.safe_load(Path(params_file or default_params_file()).read_text())


def configured_max_speed(params_file=None):
    """The field's max_speed from the parameter file (the v_max of T_min)."""
    return float(_params(params_file)['/**/field']['ros__parameters']['max_speed'])


def solo_real_time_factors(runs_dir, object_name, seed, sim_time=60.0, params_file=None, skin=True):
    """({'strict': RTF, 'pipelined': RTF}, {'strict': {node: CPU ms per control step}, 'pipelined': ...}) of one
    dpf+refine exploration alone on the machine, with the parameters and the sim parameter pipelined false
    (strictly in turn), then true, whatever the file says."""
    import yaml
    factors, cpu = {}, {}
    for label in ('strict', 'pipelined'):
        params = _params(params_file)
        params.setdefault('/**/sim', {}).setdefault('ros__parameters', {})['pipelined'] = label == 'pipelined'
        run_params = runs_dir / f'{label}-lockstep.yaml'
        run_params.write_text(yaml.safe_dump(params))
        summary = run_one(object_name, 'dpf+refine', seed, sim_time, runs_dir, run_params, tag=f'-solo-{label}',
                          skin=skin)
        factors[label] = summary.get('real_time_factor')
        cpu[label] = summary.get('cpu_ms_per_step', {})
    return factors, cpu


def physics_baseline(bag):
    """physics_replay.replay_physics of a solo run's bag, or None when that run left no replayable steps."""
    from tactex_bringup.physics_replay import replay_physics
    try:
        physics = replay_physics(bag)
    except Exception:  # a failed run's bag may be missing, unfinished or damaged  # noqa: BLE001
        return None
    return physics if physics['real_time_factor'] else None


def _result_directories(out_dir):
    """(results directory, runs directory beside it), both made."""
    out_dir = Path(out_dir)
    runs_dir = out_dir.parent / 'runs'
    out_dir.mkdir(parents=True, exist_ok=True)
    runs_dir.mkdir(parents=True, exist_ok=True)
    return out_dir, runs_dir


def solo_figures(runs_dir, object_name, seed, params_file=None, skin=True, log=print):
    """The solo runs (solo_real_time_factors) and the physics alone of the pipelined one (physics_baseline):
    (factors, CPU ms per step, physics or None, {ratio name: value})."""
    label = object_label(object_name)
    solo, solo_cpu = solo_real_time_factors(runs_dir, object_name, seed, params_file=params_file, skin=skin)
    log(f'{label} dpf+refine seed {seed}, 60 s alone: RTF {solo}, CPU ms per control step {solo_cpu}')
    physics = physics_baseline(runs_dir / f'{label}-dpf+refine-seed{seed}-solo-pipelined')
    log(f'the same run, physics alone: {physics}')
    ratios = {}
    if solo['pipelined'] and solo['strict']:
        ratios['real-time factor alone, pipelined / strict lockstep'] = solo['pipelined'] / solo['strict']
    if physics and solo['pipelined']:
        ratios['real-time factor alone, pipelined / physics alone'] = solo['pipelined'] / physics['real_time_factor']
    return solo, solo_cpu, physics, ratios


def median_of_repeats(repeats):
    """The median, figure by figure, of solo_figures results: (factors, CPU ms per step, physics or None,
    ratios). Each ratio is the median of the repeats' own ratios, since a repeat's runs share its minute's
    machine speed; the physics' joint state error is the largest of the replays' and its real-time factor the
    control period over the median time per step. An odd number of repeats gives figures one repeat measured."""
    def medians(dicts):
        keys = dict.fromkeys(key for d in dicts for key in d)
        return {key: _median([d.get(key) for d in dicts]) for key in keys}
    solo = medians([factors for factors, _, _, _ in repeats])
    cpu = {label: medians([per_node.get(label, {}) for _, per_node, _, _ in repeats])
           for label in ('strict', 'pipelined')}
    replays = [replay for _, _, replay, _ in repeats if replay]
    physics = None
    if replays:
        per_step = _median([replay['physics_ms_per_step'] for replay in replays])
        period_ms = replays[0]['physics_ms_per_step'] * replays[0]['real_time_factor']
        physics = {'steps': replays[0]['steps'], 'physics_ms_per_step': per_step,
                   'real_time_factor': period_ms / per_step,
                   'max_state_error': max(replay['max_state_error'] for replay in replays)}
    ratios = {key: value for key, value in medians([own for _, _, _, own in repeats]).items() if value is not None}
    return solo, cpu, physics, ratios


def _figure(value):
    return '—' if value is None else f'{value:.2f}'


def run_real_time_benchmark(out_dir='bench/results', object_name='receiver', seed=1, log=print, params_file=None,
                            skin=True, repeats=3):
    """The real-time part of the benchmark alone (minutes, not an hour): the solo runs and the physics alone,
    ``repeats`` times in a row because this machine's speed drifts from minute to minute, written by
    write_real_time_results; the last repeat's runs stay in the runs directory. Returns the median ratios."""
    out_dir, runs_dir = _result_directories(out_dir)
    trials = [solo_figures(runs_dir, object_name, seed, params_file, skin, log) for _ in range(repeats)]
    measured = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    return write_real_time_results(out_dir, trials, measured, object_label(object_name), seed, params_file, skin)


def write_real_time_results(out_dir, trials, measured, label, seed, params_file=None, skin=True):
    """Write the medians (median_of_repeats) of ``trials`` (solo_figures results) and every one of them to
    ``out_dir``/real_time.json and .md; returns the median ratios."""
    solo, solo_cpu, physics, ratios = median_of_repeats(trials)
    (Path(out_dir) / 'real_time.json').write_text(json.dumps(
        {'measured': measured, 'object': label, 'seed': seed,
         'params_file': params_file and str(params_file), 'skin': skin, 'repeats': len(trials),
         'solo_real_time_factor': solo, 'solo_cpu_ms_per_step': solo_cpu, 'solo_physics': physics,
         'ratios': ratios,
         'each_repeat': [{'solo_real_time_factor': f, 'solo_cpu_ms_per_step': c, 'solo_physics': p, 'ratios': r}
                         for f, c, p, r in trials]}, indent=1))
    variant = _variant(params_file, skin)
    lines = ['# Real-time factor benchmark', '', *([f'Variant: {variant}.', ''] if variant else []),
             f'Measured {measured} on {os.cpu_count()} cores, nothing else running; {len(trials)} repeats in a '
             'row, each figure their median (the joint state error: the largest).', '',
             *solo_lines(label, seed, solo, solo_cpu, physics),
             '', "## Ratios (the median of each repeat's own ratio)", '',
             *[f'- {k}: {v:.3f}' for k, v in ratios.items()],
             '', '## Each repeat', '',
             *[f"- {n}: strict {_figure(f['strict'])}, pipelined {_figure(f['pipelined'])}, physics alone "
               + (f"{p['physics_ms_per_step']:.2f} ms per control step" if p else '—')
               for n, (f, _, p, _) in enumerate(trials, 1)]]
    (Path(out_dir) / 'real_time.md').write_text('\n'.join(lines) + '\n')
    return ratios


def run_benchmark(out_dir='bench/results', strategies=STRATEGIES, objects=OBJECTS, seeds=(1, 2, 3), sim_time=180.0,
                  jobs=2, log=print, params_file=None, skin=True):
    """Run the whole benchmark and write its results; returns (table, ratios). ``params_file`` replaces the
    default node parameters and ``skin`` False gives every run the plain hand (a variant's benchmark)."""
    v_max = configured_max_speed(params_file)
    out_dir, runs_dir = _result_directories(out_dir)
    plan = [(o, s, n) for o in objects for s in strategies for n in seeds]
    times = np.arange(0.0, sim_time + 1e-9, 5.0)
    runs = []
    with parallel_commands(jobs) as (pool, commands):
        for summary in pool.map(lambda job: run_one(*job, sim_time, runs_dir, params_file, skin=skin,
                                                    commands=commands), plan):
            if 'error' in summary:
                log(f"{summary['object']} {summary['strategy']} seed {summary['seed']}: FAILED {summary['error']}")
                runs.append(summary)
                continue
            runs.append(analyse(summary, times, v_max))
            log(f"{summary['object']} {summary['strategy']} seed {summary['seed']}: coverage@5mm "
                f"{summary['coverage_5mm']:.3f}, RTF {summary['real_time_factor']}")
    labels = [object_label(o) for o in objects]
    table, ratios = aggregate(runs, strategies, labels)
    solo, solo_cpu, physics, solo_ratios = solo_figures(runs_dir, objects[0], seeds[0], params_file, skin, log)
    ratios.update(solo_ratios)
    (out_dir / 'exploration.json').write_text(json.dumps(
        {'sim_time_s': sim_time, 'seeds': list(seeds), 'jobs': jobs, 'params_file': params_file and str(params_file),
         'skin': skin, 'times_s': times.tolist(), 'runs': runs,
         'medians': table, 'ratios': ratios, 'solo_real_time_factor': solo, 'solo_cpu_ms_per_step': solo_cpu,
         'solo_physics': physics},
        indent=1))
    write_markdown(out_dir / 'exploration.md', table, ratios, sim_time, seeds, jobs,
                   (labels[0], seeds[0], solo, solo_cpu), variant=_variant(params_file, skin), physics=physics)
    plot(out_dir, runs, table, strategies, labels, times)
    return table, ratios
