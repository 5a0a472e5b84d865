"""An install that is not editable (colcon on a Jazzy machine, a wheel) carries the default parameter file."""

from pathlib import Path
import shutil
import subprocess
import sys
import zipfile

PACKAGE = Path(__file__).resolve().parents[1]
CHECKOUT_CONFIG = PACKAGE.parents[1] / 'config' / 'tactex.yaml'


def test_the_built_package_installs_the_checkouts_parameter_file_into_its_share(tmp_path):
    source = tmp_path / 'tactex_bringup'
    shutil.copytree(PACKAGE, source, ignore=shutil.ignore_patterns('build', '*.egg-info', '__pycache__'))
    subprocess.run([sys.executable, '-m', 'pip', 'wheel', '--no-deps', '--no-build-isolation', '-q', '-w',
                    str(tmp_path / 'wheel'), str(source)], check=True, capture_output=True, timeout=300)
    (wheel,) = (tmp_path / 'wheel').glob('*.whl')
    with zipfile.ZipFile(wheel) as archive:
        installed = archive.read('tactex_bringup-0.1.0.data/data/share/tactex_bringup/config/tactex.yaml')
    assert installed == CHECKOUT_CONFIG.read_bytes()
