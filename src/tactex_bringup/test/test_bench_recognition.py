"""The recognition benchmark's explorations: recorded bags are reused, failed runs are left out and named."""

from tactex_bringup.bench_recognition import run_explorations


def test_recorded_bags_are_reused_and_a_failed_run_is_left_out(tmp_path):
    recorded = tmp_path / 'cube-seed1-r0_0_0'
    recorded.mkdir()
    (recorded / 'summary.json').write_text('{}')
    lines = []
    done = run_explorations([dict(label='cube', seed=1, rotation=(0, 0, 0)),
                             dict(label='cube', seed=2, rotation=(0, 0, 0))], tmp_path, sim_time=-1.0,
                            log=lines.append)  # a negative sim time: the second run's CLI refuses it at once
    assert [job['seed'] for job in done] == [1]
    assert done[0]['bag'] == str(recorded)
    assert any('FAILED cube-seed2-r0_0_0' in line and 'sim' in line for line in lines), lines
