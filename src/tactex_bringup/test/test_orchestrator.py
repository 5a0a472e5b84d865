"""The orchestrator without a graph: parameter-file sections (checked against the graph's node names the way rcl
applies them), what a held run raises, and a stop while a run closes held until it is closed."""

import os
import re
import shutil
import signal
import time
from types import SimpleNamespace

import pytest

from tactex_bringup import orchestrator
from tactex_bringup.orchestrator import check_parameter_sections, default_params_file, GraphError


def _file(tmp_path, key):
    path = tmp_path / 'params.yaml'
    path.write_text(f'"{key}":\n  ros__parameters:\n    some_value: 1\n')
    return path


def test_the_default_file_applies_in_any_namespace():
    for namespace in ('/tactex', '/robot/left', '/'):
        check_parameter_sections(default_params_file(), namespace)


@pytest.mark.parametrize('key', ['/**', '/**/field', '/*/field', '/robot/field', 'robot/field', '/robot/*', '/*/*',
                                 '/robot/orchestrator'])
def test_a_section_rcl_applies_to_a_node_of_the_graph_passes(tmp_path, key):
    check_parameter_sections(_file(tmp_path, key), '/robot')


@pytest.mark.parametrize('key', [
    'field',           # rcl reads it as /field: not the node /robot/field
    '/tactex/vmc',     # another namespace
    '/*',              # one name: only nodes at the root
    '/**/fields',      # a typo
    '/robot/field/x',
])
def test_a_section_no_node_of_the_graph_reads_is_refused_naming_it(tmp_path, key):
    with pytest.raises(ValueError, match=re.escape(f"section '{key}' names no node of the graph (") + '.*/robot/field'):
        check_parameter_sections(_file(tmp_path, key), '/robot')


def test_nested_sections_are_matched_as_rcl_joins_them(tmp_path):
    path = tmp_path / 'params.yaml'
    path.write_text('robot:\n  field:\n    ros__parameters:\n      some_value: 1\n')
    check_parameter_sections(path, '/robot')
    path.write_text('/**:\n  fields:\n    ros__parameters:\n      some_value: 1\n')
    with pytest.raises(ValueError, match=re.escape("section '/**/fields' names no node")):
        check_parameter_sections(path, '/robot')


def test_a_file_that_is_not_text_is_refused_naming_it(tmp_path):
    path = tmp_path / 'params.yaml'
    path.write_bytes(b'/**:\n  ros__parameters:\n    \xff\xfe: 1\n')
    with pytest.raises(ValueError, match=f'^{path}: not a UTF-8 text file'):
        check_parameter_sections(path, '/tactex')


def test_a_file_that_is_not_yaml_or_not_a_mapping_is_refused_in_one_line_naming_it(tmp_path):
    path = tmp_path / 'params.yaml'
    for text, message in (('foo: [unclosed\n', "not YAML: expected ',' or ']', but got '<stream end>' at line 2"),
                          ('- 1\n', 'not a parameter file'), ('a: \x07\n', 'not YAML: unacceptable character')):
        path.write_text(text)
        with pytest.raises(ValueError, match=re.escape(f'{path}: {message}')):
            check_parameter_sections(path, '/tactex')
    path.write_text('')
    check_parameter_sections(path, '/tactex')  # an empty file sets nothing


def test_rcl_s_message_is_one_line_without_its_c_source_locations():
    error = RuntimeError("failed to initialize rcl: Couldn't parse params file: '--params-file p.yaml'. Error: "
                         'Sequence should be of same type at line_num 3\n, at /project/src/parse.c:841, at '
                         '/project/src/rcl/arguments.c:415')
    assert orchestrator.rcl_message(error) == ("Couldn't parse params file: '--params-file p.yaml'. Error: "
                                               'Sequence should be of same type at line_num 3')


def test_a_held_run_whose_recorder_failed_raises_that_not_the_missing_bag(monkeypatch, tmp_path):
    class RecorderFails:
        def __init__(self, options):
            self.bag_path, self.exit_codes = tmp_path / 'bag', {}

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def start(self):
            self.bag_path.mkdir()  # the recorder made the directory, then failed before metadata.yaml

        def explore(self, progress):
            return None, 1.0, {}

        def stop_recording(self):
            raise GraphError('the recorder exited with code -9 while finalising the bag')

    monkeypatch.setattr(orchestrator, 'Run', RecorderFails)
    monkeypatch.setattr(orchestrator, 'summarize', lambda *args: {})
    with pytest.raises(GraphError, match='code -9'):
        orchestrator.run_exploration(SimpleNamespace(summary=None), hold=lambda run, summary: None)


def test_a_stop_held_while_closing_gives_way_to_the_error_already_on_its_way_out(tmp_path, monkeypatch):
    run = orchestrator.Run(orchestrator.ExploreOptions(object='box', bag=str(tmp_path / 'bag')))

    def interrupted_close():
        shutil.rmtree(run.workdir, ignore_errors=True)
        raise KeyboardInterrupt  # what sigint_held delivers at the end of close() after a Ctrl-C meanwhile

    def raised_by(body):  # a KeyboardInterrupt escaping into pytest would end the whole session, not this test
        try:
            with run:
                body()
        except BaseException as error:  # noqa: BLE001
            return error
        return None

    def node_died():
        raise GraphError("node 'sim' was killed by SIGKILL")

    monkeypatch.setattr(run, 'close', interrupted_close)
    assert isinstance(raised_by(node_died), GraphError)
    assert isinstance(raised_by(lambda: None), KeyboardInterrupt)  # nothing else on its way out: the stop is the news


def _ctrl_c_midway(done):
    """A stand-in for a step of closing a run that gets a Ctrl-C halfway and then finishes (``done`` records it)."""
    def step(*_args, **_kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.2)  # an unheld SIGINT raises KeyboardInterrupt here, before the step is done
        done.append(True)
        return {}
    return step


def test_a_stop_while_the_run_closes_is_held_until_it_is_closed(tmp_path, monkeypatch):
    run = orchestrator.Run(orchestrator.ExploreOptions(object='box', bag=str(tmp_path / 'bag')))
    released = []
    monkeypatch.setattr(run, '_release', _ctrl_c_midway(released))
    with pytest.raises(KeyboardInterrupt):
        run.close()
    assert released and not run.workdir.exists()  # the graph stopped and the work directory went, then the stop


def test_a_stop_while_the_recorder_finalises_the_bag_is_held_until_it_has(tmp_path, monkeypatch):
    run = orchestrator.Run(orchestrator.ExploreOptions(object='box', bag=str(tmp_path / 'bag')))
    finalised = []
    monkeypatch.setattr(orchestrator, 'stop_all', _ctrl_c_midway(finalised))
    try:
        with pytest.raises(KeyboardInterrupt):
            run.stop_recording(settle=0.0)
        assert finalised
    finally:
        shutil.rmtree(run.workdir, ignore_errors=True)


def test_the_final_cloud_counts_as_received_only_when_stamped_at_or_after_the_finish():
    import rclpy
    from sensor_msgs.msg import PointCloud2
    from tactex_common.conversions import time_from_ns
    from tactex_common.domains import DomainLease
    from tactex_interfaces.msg import ExplorationStatus
    lease = DomainLease()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=lease.domain_id)
    try:
        monitor = orchestrator._Monitor(context, '/tactex')

        def cloud(seconds):
            msg = PointCloud2()
            msg.header.stamp = time_from_ns(int(seconds * 1e9))
            return msg

        monitor._on_cloud(cloud(9.5))
        assert not monitor.cloud_complete()  # no finish yet
        monitor._on_status(ExplorationStatus(state=ExplorationStatus.FINISHED, header=cloud(10.0).header))
        assert not monitor.cloud_complete()  # the last cloud is older than the finish: the summary says so
        monitor._on_cloud(cloud(10.0))
        assert monitor.cloud_complete()
        monitor._on_cloud(cloud(9.0))        # a late older one does not replace it
        assert monitor.cloud_complete() and monitor.cloud.header.stamp.sec == 10
        monitor.executor.shutdown()
        monitor.node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        lease.release()


def test_a_goal_the_field_took_whose_answer_was_lost_is_followed_not_sent_again():
    """rclpy starts a goal whose answer Fast DDS timed out sending: a resend would run the exploration twice."""
    from rclpy.task import Future

    class Client:
        def __init__(self):
            self.sent = []

        def send_goal_async(self, goal, feedback_callback=None, goal_uuid=None):
            self.sent.append(goal_uuid)
            return Future()   # the answer is lost

    client, seen = Client(), set()
    send = orchestrator.goal_sender(client, 'goal', None, seen)
    first = send()
    assert not first.done() and len(client.sent) == 1
    send()                                          # not seen in the action status yet: sent again, a new id
    assert len(client.sent) == 2 and bytes(client.sent[0].uuid) != bytes(client.sent[1].uuid)
    seen.add(bytes(client.sent[0].uuid))            # the status lists the first: the field is running it
    followed = send()
    assert len(client.sent) == 2 and followed.done()
    assert followed.result().accepted and bytes(followed.result().goal_id.uuid) == bytes(client.sent[0].uuid)
