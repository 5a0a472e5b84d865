"""Grasp-affordance benchmark: planner compute time and lift success on real explorations.

Usage: python bench/grasp_bench.py BAG [BAG ...] [--trials N] [--out bench/results]
Compute time is measured on 1k / 5k / 20k area-uniform samples (with 0.5 mm noise) of the built-in objects'
surfaces (timing only); lift success uses the final point sets of the given exploration bags, never a mesh.
"""

import argparse
import json
import os
from pathlib import Path
import statistics
import time

import numpy as np
import trimesh

from tactex_bringup.cli_grasp import lift_test
from tactex_grasp.affordances import plan_grasps
from tactex_grasp.execution import TrialConfig
from tactex_grasp.hand_model import PinchModel, default_parameters
from tactex_sim.hand_description import default_urdf_path
from tactex_sim.objects import resolve_object

SIZES = (1000, 5000, 20000)
COMPUTE_REPEATS = 7


def compute_times(params, objects=('box', 'cylinder', 'receiver'), repeats=COMPUTE_REPEATS):
    """({object: {size: median wall s}}, {object: {size: median CPU s}}) of plan_grasps on noisy surface samples.

    The CPU time of this process is the figure to compare when the machine is shared (wall time then includes
    waiting for a core).
    """
    rng = np.random.default_rng(0)
    times, cpu = {}, {}
    for name in objects:
        mesh = resolve_object(name).world_mesh()
        times[name], cpu[name] = {}, {}
        for size in SIZES:
            points, faces = trimesh.sample.sample_surface(mesh, size, seed=1)
            points = points + rng.normal(0.0, 0.0005, points.shape)
            normals = mesh.face_normals[faces]
            runs, cpu_runs = [], []
            for _ in range(repeats):
                started, cpu_started = time.perf_counter(), time.process_time()
                plan_grasps(points, normals, params)
                runs.append(time.perf_counter() - started)
                cpu_runs.append(time.process_time() - cpu_started)
            times[name][size] = statistics.median(runs)
            cpu[name][size] = statistics.median(cpu_runs)
    return times, cpu


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('bags', nargs='+')
    parser.add_argument('--trials', type=int, default=3)
    parser.add_argument('--out', default='bench/results')
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    urdf = str(default_urdf_path())
    pinch = PinchModel(urdf)
    params = default_parameters(urdf, pinch)
    plan_grasps(np.random.default_rng(0).normal(size=(50, 3)) * 0.05, np.tile([0, 0, 1.0], (50, 1)), params)
    load_before = os.getloadavg()[0]
    times, cpu = compute_times(params)
    lifts, point_lifts = [], []
    for bag in args.bags:
        for rows, config, label in ((lifts, TrialConfig(), 'soft'),
                                    (point_lifts, TrialConfig(torsional_friction=0.0), 'point contacts')):
            report = lift_test(bag, args.trials, seed=0, planner=(pinch, params), config=config)
            rows.append({k: report[k] for k in ('bag', 'object', 'seed', 'contacts', 'faces', 'affordances',
                                                'plan_time_s', 'trials', 'top1_success_rate', 'top3_success_rate')}
                        | {'exploration_sim_time_s': exploration_time(bag), 'results': report['results']})
            print(f"{bag} ({label}): {report['affordances']} affordances, top1 {report['top1_success_rate']:.2f}, "
                  f"top3 {report['top3_success_rate']:.2f}", flush=True)
    total = sum(r['trials'] for r in lifts)
    summary = {
        'compute_time_s': times,
        'compute_cpu_time_s': cpu,
        'compute_time_5k_max_s': max(t[5000] for t in times.values()),
        'compute_cpu_time_5k_max_s': max(t[5000] for t in cpu.values()),
        'load_average_1min': load_before, 'cpu_count': os.cpu_count(),
        'trials': total,
        'top1_success_rate': sum(r['top1_success_rate'] * r['trials'] for r in lifts) / total,
        'top3_success_rate': sum(r['top3_success_rate'] * r['trials'] for r in lifts) / total,
        'per_object': {},
        'bags': lifts,
        'torsional_friction_m': TrialConfig().torsional_friction,
        'top1_swing_deg_median': swing_median(lifts),
        'point_contacts': {
            'top1_success_rate': sum(r['top1_success_rate'] * r['trials'] for r in point_lifts) / total,
            'top3_success_rate': sum(r['top3_success_rate'] * r['trials'] for r in point_lifts) / total,
            'top1_swing_deg_median': swing_median(point_lifts),
            'per_object': per_object(point_lifts), 'bags': point_lifts},
        'parameters': {k: v for k, v in vars(params).items()},
    }
    summary['per_object'] = per_object(lifts)
    (out / 'grasp.json').write_text(json.dumps(summary, indent=2))
    write_markdown(out / 'grasp.md', summary)
    plot(out / 'grasp.png', summary)


def exploration_time(bag):
    """Sim time the bag's exploration ran [s] (its summary.json)."""
    return json.loads((Path(bag) / 'summary.json').read_text())['sim_time_s']


def per_object(lifts):
    """Trial-weighted success per object; posed variants (``box__r0_0_35``) count as their object."""
    groups = {}
    for row in lifts:
        groups.setdefault(row['object'].split('__')[0], []).append(row)
    table = {}
    for name, rows in sorted(groups.items()):
        n = sum(r['trials'] for r in rows)
        table[name] = {
            'bags': len(rows), 'trials': n,
            'with_affordances': sum(1 for r in rows if r['affordances']),
            'top1_success_rate': sum(r['top1_success_rate'] * r['trials'] for r in rows) / n,
            'top3_success_rate': sum(r['top3_success_rate'] * r['trials'] for r in rows) / n}
    return table


def swing_median(lifts):
    """Median rotation of the object in the hand over the top-1 grasps that lifted it [deg]."""
    swings = [o['ranks'][0]['swing_deg'] for r in lifts for o in r['results']
              if o['ranks'] and o['ranks'][0]['success']]
    return float(np.median(swings)) if swings else None


def _held(outcome):
    return any(rank.get('held') for rank in outcome['ranks'])


def held_trials(lift):
    """Trials of one bag whose object cannot rest in its explored pose and was held by the fixture
    (execution.TrialConfig.hold_unrestable)."""
    return sum(_held(outcome) for outcome in lift['results'])


def write_markdown(path, summary):
    """The benchmark table."""
    lines = ['# Grasp affordances benchmark', '',
             f"## Planner compute time (median of {COMPUTE_REPEATS}, seconds; wall / CPU of the process; 1-min load "
             f"average {summary['load_average_1min']:.1f} on {summary['cpu_count']} cores)", '',
             '| object | ' + ' | '.join(f'{s // 1000}k' for s in SIZES) + ' |',
             '|---|' + '---|' * len(SIZES)]
    for name, row in summary['compute_time_s'].items():
        cpu = summary['compute_cpu_time_s'][name]
        lines.append(f'| {name} | ' + ' | '.join(f'{row[s]:.3f} / {cpu[s]:.3f}' for s in SIZES) + ' |')
    budgets = sorted({round(r['exploration_sim_time_s']) for r in summary['bags']})
    lines += ['', '## Lift success (points from real explorations of ' + ' / '.join(map(str, budgets))
              + ' s sim; trials = explored pose + seeded perturbations of ±5 mm, ±5°)', '',
              '| bag | contacts | affordances | trials | held in fixture | top-1 | top-3 |',
              '|---|---|---|---|---|---|---|']
    for r in summary['bags']:
        lines.append(f"| {Path(r['bag']).name} | {r['contacts']} | {r['affordances']} | {r['trials']} | "
                     f"{held_trials(r)} | {r['top1_success_rate']:.2f} | {r['top3_success_rate']:.2f} |")
    lines += ['', '| object | bags | bags with affordances | trials | top-1 | top-3 |', '|---|---|---|---|---|---|']
    for name, r in summary['per_object'].items():
        lines.append(f"| {name} | {r['bags']} | {r['with_affordances']} | {r['trials']} | "
                     f"{r['top1_success_rate']:.2f} | {r['top3_success_rate']:.2f} |")
    point = summary['point_contacts']
    lines += ['', f"Contact model: soft fingers (torsional friction {summary['torsional_friction_m'] * 1e3:.1f} mm "
              'x normal force x friction about each contact normal). Ablation, same bags and trials, point '
              f"contacts (0): top-1 {point['top1_success_rate']:.2f}, top-3 {point['top3_success_rate']:.2f} ("
              + ', '.join(f"{n} {r['top1_success_rate']:.2f}" for n, r in point['per_object'].items()) + '). '
              'Median rotation of the object in the hand over the lifted top-1 grasps: '
              f"{_fmt_deg(summary['top1_swing_deg_median'])} soft, {_fmt_deg(point['top1_swing_deg_median'])} "
              'point contacts.']
    resting = [o for r in summary['bags'] for o in r['results'] if not _held(o)]
    lines += ['', f"Overall: {summary['trials']} trials, top-1 {summary['top1_success_rate']:.2f}, "
              f"top-3 {summary['top3_success_rate']:.2f}.", '',
              'Held in fixture: the object, explored in a pose it cannot rest in on a table (tilted), tips over '
              'while settling; it is put back and held in its explored pose until the hand has closed, then '
              'released for the lift. Over the '
              f"{len(resting)} trials whose object rests in its explored pose: top-1 "
              f"{np.mean([bool(o['ranks']) and o['ranks'][0]['success'] for o in resting]):.2f}.", '']
    path.write_text('\n'.join(lines))


def _fmt_deg(value):
    return 'n/a' if value is None else f'{value:.0f} deg'


def plot(path, summary):
    """Compute time against contacts, and lift success per object."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4), dpi=120)
    for name, row in summary['compute_cpu_time_s'].items():
        left.plot(SIZES, [row[s] * 1e3 for s in SIZES], 'o-', label=f'{name} (CPU)')
    left.axhline(100, color='k', linestyle='--', linewidth=0.8, label='100 ms')
    left.set_xscale('log')
    left.set_yscale('log')
    left.set_xlabel('contacts')
    left.set_ylabel('planner time [ms]')
    left.legend()
    names = list(summary['per_object'])
    x = np.arange(len(names))
    point = summary['point_contacts']['per_object']
    right.bar(x - 0.27, [summary['per_object'][n]['top1_success_rate'] for n in names], 0.27, label='top-1')
    right.bar(x, [summary['per_object'][n]['top3_success_rate'] for n in names], 0.27, label='top-3')
    right.bar(x + 0.27, [point[n]['top1_success_rate'] for n in names], 0.27, label='top-1, point contacts')
    right.set_xticks(x, names)
    right.set_ylim(0, 1)
    right.set_ylabel('lift success')
    right.legend()
    figure.tight_layout()
    figure.savefig(path)


if __name__ == '__main__':
    main()
