"""Each package.xml declares the ROS packages its code and tests import, and no dependency cycle exists.

colcon orders packages by their manifests alone: an undeclared import works here only because every package
sits in one venv, and a cycle (even through a test dependency) stops `colcon test` on a Jazzy install.
"""

import ast
import os
from pathlib import Path
import sys
import xml.etree.ElementTree as ElementTree

REPO = Path(__file__).resolve().parents[1]

RUNTIME_TAGS = ('depend', 'build_depend', 'exec_depend', 'build_export_depend', 'buildtool_depend')
ALL_TAGS = RUNTIME_TAGS + ('test_depend',)


def _manifests():
    """Package name -> (directory, {tag: set of dependency names})."""
    manifests = {}
    for path in sorted((REPO / 'src').glob('*/package.xml')):
        root = ElementTree.parse(path).getroot()
        tags = {tag: {element.text.strip() for element in root.findall(tag)} for tag in ALL_TAGS}
        manifests[root.findtext('name').strip()] = (path.parent, tags)
    return manifests


def _ament_packages():
    """Names of the ROS packages installed in the ament prefixes (the ament index)."""
    names = set()
    for prefix in os.environ.get('AMENT_PREFIX_PATH', sys.prefix).split(os.pathsep):
        index = Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages'
        if index.is_dir():
            names.update(entry.name for entry in index.iterdir())
    return names


def _imported_top_names(files):
    """Top-level module names imported anywhere in ``files`` (also inside functions)."""
    names = set()
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split('.')[0])
    return names


def test_every_imported_ros_package_is_declared():
    manifests = _manifests()
    ros_packages = _ament_packages() | set(manifests)
    missing = []
    for name, (directory, tags) in manifests.items():
        runtime = set().union(*(tags[tag] for tag in RUNTIME_TAGS))
        sources = [path for path in directory.rglob('*.py') if 'test' not in path.relative_to(directory).parts]
        tests = list((directory / 'test').rglob('*.py'))
        for imported in _imported_top_names(sources) & ros_packages - {name}:
            if imported not in runtime:
                missing.append(f'{name} imports {imported}')
        for imported in _imported_top_names(tests) & ros_packages - {name}:
            if imported not in runtime | tags['test_depend']:
                missing.append(f'{name} tests import {imported}')
    assert not missing, missing


def test_the_packages_depend_on_each_other_without_a_cycle():
    manifests = _manifests()
    edges = {name: set().union(*tags.values()) & set(manifests) for name, (_, tags) in manifests.items()}
    visiting, done = [], set()

    def visit(name):
        assert name not in visiting, f'dependency cycle: {" -> ".join(visiting[visiting.index(name):] + [name])}'
        if name in done:
            return
        visiting.append(name)
        for dependency in sorted(edges[name]):
            visit(dependency)
        visiting.pop()
        done.add(name)

    for name in sorted(edges):
        visit(name)


def test_the_check_finds_the_packages_and_their_imports():
    """The two checks above pass vacuously if they see no package or no import."""
    manifests = _manifests()
    assert {'tactex_sim', 'tactex_field', 'tactex_vmc', 'tactex_grasp', 'tactex_recog', 'tactex_bringup',
            'tactex_common', 'tactex_interfaces'} <= set(manifests)
    assert {'rclpy', 'sensor_msgs'} <= _ament_packages()
    directory = manifests['tactex_field'][0]
    assert {'rclpy', 'tactex_common', 'tactex_interfaces'} <= _imported_top_names(directory.rglob('*.py'))
