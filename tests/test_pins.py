"""constraints.txt pins the whole tested closure of requirements.txt, and this venv holds it.

A dependency of a dependency that is not pinned drifts on a fresh machine the day a new release lands; the setup
installs with `-c constraints.txt`, so a pin that disagrees with requirements.txt or misses a wheel pip installed
would only show there.
"""

from pathlib import Path
import re
import runpy

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
import pytest

REPO = Path(__file__).resolve().parents[1]
PIN = re.compile(r'^([A-Za-z0-9_.-]+)(\[[^\]]*\])?==(\S+)$')
# What the constraints are made from: the same selection of the venv's distributions the test checks.
pinned_distributions = runpy.run_path(str(REPO / 'scripts' / 'freeze_constraints.py'))['pinned_distributions']


def _pins(path):
    """{canonical name: version} of a requirements-style file; every line that is not a comment must be a pin."""
    pins = {}
    for number, line in enumerate(path.read_text().splitlines(), 1):
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        match = PIN.match(line)
        assert match, f'{path.name}:{number}: not an exact pin: {line!r}'
        pins[canonicalize_name(match.group(1))] = match.group(3)
    return pins


def test_constraints_agree_with_requirements():
    requirements, constraints = _pins(REPO / 'requirements.txt'), _pins(REPO / 'constraints.txt')
    disagree = {name: (version, constraints.get(name)) for name, version in requirements.items()
                if constraints.get(name) != version}
    assert not disagree, f'requirements.txt pin -> constraints.txt pin: {disagree}'




@pytest.mark.skipif(not (REPO / '.venv').is_dir(), reason='checks the venv the setup made')
def test_venv_holds_the_constraints():
    constraints = _pins(REPO / 'constraints.txt')
    installed = {canonicalize_name(name): dist for name, dist in pinned_distributions().items()}
    wrong = {name: (version, installed[name].version if name in installed else None)
             for name, version in constraints.items() if name not in installed or installed[name].version != version}
    assert not wrong, f'constraints.txt pin -> installed version (regenerate: scripts/freeze_constraints.py): {wrong}'
    # A wheel something installed depends on must be pinned too; one a developer added by hand need not be.
    required = {canonicalize_name(requirement.name) for dist in installed.values() for requirement in
                map(Requirement, dist.requires or ()) if not requirement.marker
                or requirement.marker.evaluate({'extra': ''})}
    unpinned = sorted(name for name in required & set(installed) if name not in constraints)
    assert not unpinned, f'installed as a dependency but not in constraints.txt: {unpinned}'
