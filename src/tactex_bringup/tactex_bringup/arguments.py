"""Argument types of the ``tactex`` command line, each refusing a bad value with a message argparse prefixes
with the option's name (exit 2), and checks of arguments a run needs usable before it starts (ValueError
naming the option: exit 2 too)."""

import argparse
import math

from tactex_field.exploration import MAX_SIM_TIME_BUDGET


def positive(text):
    """A finite number > 0."""
    value = float(text)
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text}')
    return value


def sim_time(text):
    """A sim-time budget [s] that an Explore goal accepts (``validate_goal``): in (0, MAX_SIM_TIME_BUDGET]."""
    value = positive(text)
    if value > MAX_SIM_TIME_BUDGET:
        raise argparse.ArgumentTypeError(f'must be at most {MAX_SIM_TIME_BUDGET:g} s, got {text}')
    return value


def positive_int(text):
    """An integer > 0."""
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f'must be a positive integer, got {text}')
    return value


def positive_int32(text):
    """An integer in [1, 2^31): a count sent in an int32 message field, which a larger one would wrap."""
    value = positive_int(text)
    if value >= 2**31:
        raise argparse.ArgumentTypeError(f'must be below 2^31, got {text}')
    return value


def seed(text):
    """A seed in [0, 2^31)."""
    value = int(text)
    if not 0 <= value < 2**31:
        raise argparse.ArgumentTypeError(f'must be in [0, 2^31), got {text}')
    return value


def port(text):
    """A TCP port number in [1, 65535]."""
    value = int(text)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f'must be a TCP port in [1, 65535], got {text}')
    return value


def domain_id(text):
    """A ROS_DOMAIN_ID a run may use (tactex_common.domains.check_domain_id)."""
    from tactex_common.domains import check_domain_id, MAX_DOMAIN_ID
    try:
        return check_domain_id(int(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be a ROS_DOMAIN_ID in [0, {MAX_DOMAIN_ID}], got {text}') from None


def namespace(text):
    """A valid ROS namespace, made absolute ('tactex' -> '/tactex'): the nodes' remapping needs it so."""
    from rclpy.exceptions import InvalidNamespaceException  # here: rclpy takes a while to import
    from rclpy.validate_namespace import validate_namespace
    absolute = text if text.startswith('/') else f'/{text}'
    try:
        validate_namespace(absolute)
    except InvalidNamespaceException as error:  # its message's first line says why; the rest draws a caret
        reason = str(error).splitlines()[0].removeprefix('Invalid namespace: ').rstrip(':')
        raise argparse.ArgumentTypeError(f"'{text}' is not a ROS namespace: {reason}") from None
    return absolute


def require_free_port(number, option):
    """Raise ValueError naming ``option`` when this host's TCP port ``number`` is taken (checked before the graph
    starts, so that a port in use costs one line, not a run)."""
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(('127.0.0.1', number))
        except OSError as error:
            raise ValueError(f'{option} {number}: {error.strerror}') from None


def require_output_directory(path, option):
    """Raise ValueError naming ``option`` when ``path`` cannot become a directory this process writes in: a file,
    below a file, or in or below a directory no file can be created in (permissions, a read-only or virtual file
    system). Checked before a run, which would otherwise fail only at its end; missing directories are made then."""
    from pathlib import Path
    _require_writable_directory(Path(path), path, option)


def require_output_file(path, option):
    """Raise ValueError naming ``option`` when ``path`` cannot become a file this process writes: a directory, a
    file it may not write, below a file, or in or below a directory no file can be created in. Checked before a
    run, which would otherwise fail only at its end; missing directories are made then."""
    import os
    from pathlib import Path
    target = Path(path)
    if target.is_dir():
        raise ValueError(f'{option} {path}: is a directory')
    if target.exists():  # written in place: its own permission counts, not its directory's (/dev/null)
        if not os.access(target, os.W_OK):
            raise ValueError(f'{option} {path}: not writable')
        return
    _require_writable_directory(target.parent, path, option)


def write_output_json(path, data, indent=2):
    """Write ``data`` as JSON to the output file ``path`` that ``require_output_file`` passed, making its missing
    directories."""
    import json
    from pathlib import Path
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(data, indent=indent), encoding='utf-8')


def _require_writable_directory(directory, path, option):
    """Raise ValueError naming ``option`` and ``path`` unless ``directory`` is, or lies below, a directory that a
    file can be created in. Nothing is made: the output may lie in a bag directory the run has yet to create."""
    import tempfile
    existing = next(candidate for candidate in (directory.absolute(), *directory.absolute().parents)
                    if candidate.exists())
    if not existing.is_dir():
        raise ValueError(f'{option} {path}: {existing} is not a directory')
    try:
        tempfile.TemporaryFile(dir=existing).close()  # the one sure test: access() says yes to root on /proc
    except OSError as error:
        raise ValueError(f'{option} {path}: cannot write in {existing}: {error.strerror}') from None
