"""Write constraints.txt: the exact version of every wheel pip installed into the venv (the full closure of
requirements.txt), so a fresh setup resolves the dependencies of dependencies to what was tested.

Usage, after changing requirements.txt and running `make setup`: .venv/bin/python scripts/freeze_constraints.py
Left out: editable installs (the tactex packages) and distributions pip did not install (the egg-info the ROS
wheels and the interface build carry inside them, which no index serves).
"""

from importlib import metadata
from pathlib import Path

HEADER = ('# The full closure of requirements.txt as tested, pinned (setup installs with -c constraints.txt).\n'
          '# Regenerate after changing requirements.txt: .venv/bin/python scripts/freeze_constraints.py\n')


def pinned_distributions():
    """{name: distribution} of every distribution pip installed from an index."""
    return {dist.metadata['Name']: dist for dist in metadata.distributions()
            if (dist.read_text('INSTALLER') or '').strip() == 'pip' and dist.read_text('direct_url.json') is None}


def main():
    """Write constraints.txt next to requirements.txt."""
    pins = {name: dist.version for name, dist in pinned_distributions().items()}
    path = Path(__file__).resolve().parent.parent / 'constraints.txt'
    path.write_text(HEADER + ''.join(f'{name}=={pins[name]}\n' for name in sorted(pins, key=str.lower)))
    print(f'wrote {len(pins)} pins to {path}')


if __name__ == '__main__':
    main()
