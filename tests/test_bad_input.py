"""Bad input never kills a node: fuzzed Explore goals, malformed lockstep messages, bad parameters."""

import math
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

from hypothesis import HealthCheck, given, settings, strategies as st
import pytest
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from action_msgs.msg import GoalStatus
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, PointCloud2

from tactex_common.domains import DomainLease, ros_environment
from tactex_common.qos import LOCKSTEP
from tactex_common.resend import resend_until_answered
from tactex_common.testing import call as call_service
from tactex_interfaces.action import Explore
from tactex_sim.hand_description import default_urdf_path
from tactex_sim.objects import resolve_object

LEASE = DomainLease()  # this module's own ROS domain while the test process runs
REPO = Path(__file__).resolve().parents[1]


def node_env():
    return ros_environment(LEASE.domain_id)


def start(module, *params, namespace='/fz'):
    args = [sys.executable, '-m', module, '--ros-args', '-r', f'__ns:={namespace}',
            '--params-file', str(REPO / 'config' / 'tactex.yaml')]
    for name, value in params:
        args += ['-p', f'{name}:={value}']
    log = tempfile.TemporaryFile()  # a file, not a pipe: a node logging into a full pipe would block
    process = subprocess.Popen(args, env=node_env(), stdout=log, stderr=subprocess.STDOUT)
    process.log = log
    return process


def output_of(process):
    """What a process started by ``start`` has written so far."""
    process.log.seek(0)
    return process.log.read().decode(errors='replace')


@pytest.fixture(scope='module')
def ros():
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=LEASE.domain_id)
    node = Node('fuzzer', namespace='/fz', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    yield node, executor
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def wait(executor, future, what, timeout=60.0):
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert future.done(), f'no answer to {what} within {timeout:.0f} s'
    return future.result()


finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6)
anything = st.one_of(finite, st.just(math.nan), st.just(math.inf), st.just(-math.inf), st.just(0.0),
                     st.just(1e300), st.just(-1e300))  # finite, but overflowing what a node computes from them


@pytest.mark.timeout(900)
@pytest.mark.parametrize('examples', [150, pytest.param(1000, marks=pytest.mark.slow)])
def test_fuzzed_explore_goals_are_answered_and_the_field_survives(ros, examples):
    node, executor = ros
    field = start('tactex_field.field_node')
    try:
        client = ActionClient(node, Explore, 'explore')
        deadline = time.monotonic() + 30
        while not client.server_is_ready() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert client.server_is_ready()
        # A ready server may not have matched its answer path yet (the first answer can be lost, resend.py): an
        # empty goal (accepted, then aborted by the field) sent until it is answered before the fuzzing.
        assert resend_until_answered(lambda: client.send_goal_async(Explore.Goal()),
                                     lambda period: executor.spin_once(timeout_sec=period), 5.0, 60.0,
                                     'Explore goal').accepted
        answered = []

        @settings(max_examples=examples, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
        @given(budget=anything, strategy=st.sampled_from(['', 'dpf', 'dpf+refine', 'random', 'magic', '\x00']),
               seed=st.integers(0, 2**32 - 1), values=st.lists(anything, min_size=10, max_size=10))
        def send(budget, strategy, seed, values):
            goal = Explore.Goal(sim_time_budget=budget, strategy=strategy, seed=seed)
            pose = goal.object_pose_estimate
            p, q, s = pose.position, pose.orientation, goal.object_size_estimate
            p.x, p.y, p.z, q.x, q.y, q.z, q.w, s.x, s.y, s.z = values
            handle = wait(executor, client.send_goal_async(goal), f'the goal {goal}')
            assert handle.accepted
            result_future = handle.get_result_async()
            deadline = time.monotonic() + 2.0
            while not result_future.done() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.02)
            if not result_future.done():  # a valid goal: it waits for the (absent) sim; cancel it
                wait(executor, handle.cancel_goal_async(), f'the cancel of {goal}')
                # No step comes, yet the cancel ends the run, so the next goal is not refused as a second one.
                ended = wait(executor, result_future, f'the canceled result of {goal}', timeout=10.0)
                assert ended.status == GoalStatus.STATUS_CANCELED, ended
                answered.append('valid')
                return
            result = result_future.result().result
            assert not result.success and result.message  # rejected with a reason
            answered.append(result.message)

        send()
        # a goal valid but for a finite budget too long for the nanosecond clock (random values are rarely a
        # unit quaternion, so the fuzzing above seldom gets that far)
        huge = Explore.Goal(sim_time_budget=1e300, strategy='dpf')
        huge.object_pose_estimate.orientation.w = 1.0
        huge.object_size_estimate.x = huge.object_size_estimate.y = huge.object_size_estimate.z = 0.1
        handle = wait(executor, client.send_goal_async(huge), 'the goal of a 1e300 s budget')
        result = wait(executor, handle.get_result_async(), 'the result of a 1e300 s budget').result
        assert not result.success and 'sim_time_budget' in result.message
        # malformed lockstep inputs are dropped too (a NaN contact would poison the field)
        from tactex_interfaces.msg import RcpState, RcpStateArray, TactileContactArray
        bad_contact = TactileContactArray(sensor=['palm_sensor'], sensor_id=[0], in_contact=[True],
                                          position=[math.nan, 0.0, 0.0], normal=[0.0, 0.0, 1.0], force=[1.0])
        node.create_publisher(TactileContactArray, 'contacts', LOCKSTEP).publish(bad_contact)
        bad_state = RcpState(name='palm_sensor')
        bad_state.velocity.z = math.inf
        node.create_publisher(RcpStateArray, 'rcp_states', LOCKSTEP).publish(RcpStateArray(rcps=[bad_state]))
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert field.poll() is None, output_of(field)
        assert 'taken as no contact' in output_of(field) and 'dropping rcp_states' in output_of(field)
        rejected = [a for a in answered if a != 'valid']
        assert len(answered) == examples and rejected
        assert 'an exploration is already running' not in rejected
        assert any('sim_time_budget' in m for m in rejected) and len(set(rejected)) >= 3  # specific reasons
    finally:
        field.terminate()
        field.wait(timeout=10)


def test_a_malformed_contact_is_no_contact_and_the_field_still_answers_the_step(ros):
    from tactex_interfaces.msg import RcpState, RcpStateArray, RcpTargetArray, TactileContactArray
    node, executor = ros
    field = start('tactex_field.field_node', ('markers_every', '1'), namespace='/fc')
    try:
        client = ActionClient(node, Explore, '/fc/explore')
        targets, sources = [], []
        node.create_subscription(RcpTargetArray, '/fc/rcp_targets', targets.append, LOCKSTEP)
        node.create_subscription(PointCloud2, '/fc/field_sources', sources.append, LOCKSTEP)
        goal = Explore.Goal(sim_time_budget=10.0, strategy='dpf')
        goal.object_pose_estimate.position.z = 0.25
        goal.object_pose_estimate.orientation.w = 1.0
        goal.object_size_estimate.x = goal.object_size_estimate.y = goal.object_size_estimate.z = 0.1
        deadline = time.monotonic() + 30
        while not client.server_is_ready() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        handle = resend_until_answered(lambda: client.send_goal_async(goal),
                                       lambda period: executor.spin_once(timeout_sec=period), 5.0, 60.0,
                                       'Explore goal')
        assert handle.accepted
        names = ['thumb_tip_sensor', 'index_tip_sensor', 'middle_tip_sensor', 'ring_tip_sensor',
                 'little_tip_sensor', 'palm_sensor']
        states = RcpStateArray(rcps=[RcpState(name=name) for name in names])
        for index, state in enumerate(states.rcps):
            state.position.x, state.position.z = 0.02 * index, 0.4
        # One sensor's reading beyond 1 km and one with a NaN normal, beside a good one.
        contacts = TactileContactArray(sensor=['thumb_tip_sensor', 'index_tip_sensor', 'palm_sensor'],
                                       sensor_id=[0, 1, 5], in_contact=[True, True, True],
                                       position=[2e3, 0.0, 0.3, 0.0, 0.0, 0.3, 0.1, 0.0, 0.3],
                                       normal=[0.0, 0.0, 1.0, math.nan, 0.0, 1.0, 0.0, 0.0, 1.0],
                                       force=[1.0, 1.0, 1.0])
        states_pub = node.create_publisher(RcpStateArray, '/fc/rcp_states', LOCKSTEP)
        contacts_pub = node.create_publisher(TactileContactArray, '/fc/contacts', LOCKSTEP)
        states_pub.publish(states)
        contacts_pub.publish(contacts)
        deadline = time.monotonic() + 20.0
        while not (targets and sources) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert targets, f'the step was not answered: {output_of(field)}'
        assert [target.name for target in targets[0].targets] == names
        assert '2 contacts with non-finite positions' in output_of(field)
        assert sources, 'markers_every 1 published no field_sources at the first step'
        # The same step again: not answered a second time (time runs forward only)
        states_pub.publish(states)
        contacts_pub.publish(contacts)
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert len(targets) == 1 and 'not after the last answered' in output_of(field)
        # No further step comes: the cancel still ends the run.
        wait(executor, handle.cancel_goal_async(), 'the cancel')
        ended = wait(executor, handle.get_result_async(), 'the canceled result', timeout=10.0)
        assert ended.status == GoalStatus.STATUS_CANCELED and ended.result.steps == 1
        assert field.poll() is None, output_of(field)
    finally:
        field.terminate()
        field.wait(timeout=10)


@pytest.mark.parametrize('yaml_text, named', [
    ('/**/orchestrator:\n  ros__parameters:\n    estimate_position_noise: -1.0\n', 'estimate_position_noise'),
    ('/**/field:\n  ros__parameters: [1, 2\n', 'bad.yaml'),
    ('/**/orchestrator:\n  ros__parameters:\n    estimate_position_nosie: 0.01\n', 'estimate_position_nosie'),
    ('/**/fields:\n  ros__parameters:\n    max_speed: 0.5\n', "section '/**/fields'"),
])
def test_explore_stops_on_a_bad_orchestrator_parameter_naming_it(tmp_path, yaml_text, named):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml_text)
    process = subprocess.run([str(Path(sys.executable).with_name('tactex')), 'explore', '--sim-time', '1',
                              '--params-file', str(bad), '--bag', str(tmp_path / 'bag'), '--no-progress'],
                             env=node_env(), capture_output=True, text=True, timeout=120)
    assert process.returncode == 2
    assert 'Traceback' not in process.stderr and named in process.stderr.strip().splitlines()[-1]
    assert not (tmp_path / 'bag').exists()  # stopped before any node started


@pytest.mark.timeout(150)
def test_a_graph_that_is_not_ready_in_time_names_what_it_waited_for(tmp_path, monkeypatch):
    from tactex_bringup.orchestrator import ExploreOptions, GraphError, run_exploration
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    options = ExploreOptions(object='box', sim_time=1.0, bag=str(tmp_path / 'bag'), startup_timeout=40.0,
                             extra={'recorder': {'topic_prefixes': ['/tactex/contact_cloud']}})
    waited_for = "not ready within 40 s, still waiting for .*the recorder's subscriptions of "
    with pytest.raises(GraphError, match=waited_for) as error:
        run_exploration(options)
    named = str(error.value).rsplit(' of ', 1)[1].split(', ')
    assert '/tactex/rcp_states' in named and '/tactex/contact_cloud' not in named


@pytest.mark.timeout(120)
def test_malformed_joint_commands_are_dropped_and_the_sim_holds_its_step(ros):
    node, executor = ros
    scene = resolve_object('box')
    sim = start('tactex_sim.sim_node', ('urdf_path', default_urdf_path()), ('object_mesh', scene.mesh_path))
    try:
        clocks = []
        node.create_subscription(Clock, '/clock', lambda m: clocks.append(m.clock.nanosec + m.clock.sec * 10**9),
                                 LOCKSTEP)
        publisher = node.create_publisher(JointState, 'joint_commands', LOCKSTEP)
        deadline = time.monotonic() + 30
        while not clocks and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert clocks == [0]
        bad = [JointState(name=['arm_x'], velocity=[math.nan]),
               JointState(name=['arm_x', 'arm_y'], velocity=[0.1]),
               JointState(name=['no_such_joint'], velocity=[0.1]),
               JointState(name=['arm_x'], velocity=[math.inf])]
        future = JointState(name=['arm_x'], velocity=[0.1])
        future.header.stamp.sec = 5  # not the current step
        for message in bad + [future]:
            publisher.publish(message)
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert sim.poll() is None and clocks == [0]  # alive, and it did not step on bad input
        publisher.publish(JointState(name=['arm_x'], velocity=[0.01]))  # a good command for step 0
        end = time.monotonic() + 10.0
        while len(clocks) < 2 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert clocks[:2] == [0, 40_000_000]
    finally:
        sim.terminate()
        sim.wait(timeout=10)


@pytest.mark.parametrize('module, name, value', [
    ('tactex_field.field_node', 'max_speed', '-1.0'),
    ('tactex_field.field_node', 'coverage_target', '5.0'),      # within the former [0, 1000] of every field
    ('tactex_field.field_node', 'viewpoint_radius_scale', '500.0'),
    ('tactex_field.field_node', 'default_strategy', 'teleport'),
    ('tactex_field.field_node', 'refine_method', 'delaunay'),
    ('tactex_field.field_node', 'pivot_radii', '[0.0]'),
    ('tactex_field.field_node', 'rcp_names', "['palm_sensor', 'palm_sensor']"),  # the vmc would drop every target
    ('tactex_sim.tactile_node', 'normal_source', 'guess'),
    ('tactex_vmc.vmc_node', 'velocity_scale', '7.0'),
    ('tactex_vmc.vmc_node', 'rcp_frames', "['palm_sensor', 'palm_sensor']"),
    ('tactex_grasp.grasp_node', 'min_points', '300000'),       # in range, but above max_points
    ('tactex_recog.recog_node', 'min_points', '60000'),
])
def test_out_of_range_parameters_stop_the_node_naming_the_parameter(module, name, value):
    extra = [] if module != 'tactex_sim.tactile_node' and module != 'tactex_vmc.vmc_node' \
        else [('urdf_path', default_urdf_path())]
    process = start(module, *extra, (name, value))
    process.wait(timeout=60)
    assert process.returncode == 2
    assert name in output_of(process)


def test_an_undeclared_parameter_stops_the_node_naming_it():
    process = start('tactex_field.field_node', ('max_sped', '0.5'))  # misspelt: max_speed
    process.wait(timeout=60)
    assert process.returncode == 2 and "no parameter 'max_sped'" in output_of(process)


def test_malformed_parameter_file_stops_the_node_naming_the_file(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**/field:\n  ros__parameters:\n    max_speed: [1, 2\n')
    process = subprocess.Popen([sys.executable, '-m', 'tactex_field.field_node', '--ros-args', '--params-file',
                                str(bad)], env=node_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, errors = process.communicate(timeout=60)
    assert process.returncode == 2
    assert 'Traceback' not in errors and str(bad) in errors.strip().splitlines()[-1]


@pytest.mark.timeout(120)
def test_malformed_states_contacts_and_targets_are_dropped_by_vmc_and_tactile(ros):
    from tactex_interfaces.msg import RawContactArray, RcpStateArray, RcpTarget, RcpTargetArray, TactileContactArray
    from tactex_vmc.kinematics import HandKinematics
    _, executor = ros
    # a namespace of its own: the other tests' transient-local joint_commands must not reach this one
    node = Node('topic_fuzzer', namespace='/fz_topics', context=executor.context)
    executor.add_node(node)
    vmc = start('tactex_vmc.vmc_node', ('urdf_path', default_urdf_path()), namespace='/fz_topics')
    tactile = start('tactex_sim.tactile_node', ('urdf_path', default_urdf_path()), namespace='/fz_topics')
    try:
        states, contacts, commands = [], [], []
        node.create_subscription(RcpStateArray, 'rcp_states', states.append, LOCKSTEP)
        node.create_subscription(TactileContactArray, 'contacts', contacts.append, LOCKSTEP)
        node.create_subscription(JointState, 'joint_commands', commands.append, LOCKSTEP)
        joints = node.create_publisher(JointState, 'joint_states', LOCKSTEP)
        raw = node.create_publisher(RawContactArray, 'raw_contacts', LOCKSTEP)
        targets = node.create_publisher(RcpTargetArray, 'rcp_targets', LOCKSTEP)
        deadline = time.monotonic() + 30
        while (joints.get_subscription_count() == 0 or raw.get_subscription_count() == 0) \
                and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        names = HandKinematics(default_urdf_path(), []).joint_names

        def spin(seconds):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)

        twice = names + names[:1]
        for bad in (JointState(name=names, position=[0.0] * (len(names) - 1), velocity=[0.0] * len(names)),
                    JointState(name=names, position=[math.nan] * len(names), velocity=[0.0] * len(names)),
                    JointState(name=['no_such_joint'], position=[0.0], velocity=[0.0]),
                    JointState(name=twice, position=[0.0] * len(twice), velocity=[0.0] * len(twice))):
            joints.publish(bad)
        targets.publish(RcpTargetArray(targets=[RcpTarget(name='nowhere')]))  # before any state: dropped
        # a step before sim time began: dropped, not a crash (the noise generator takes no negative seed)
        early = RawContactArray()
        early.header.stamp.sec = -1
        raw.publish(early)
        # an unknown sensor, a NaN force, a zero orientation quaternion and a point 1e306 m away (each dropped
        # alone), then arrays that do not fit (the whole step dropped)
        raw.publish(RawContactArray(sensor_id=[999, 0, 1, 2], sensor=['x'] * 4, sensor_position=[0.0] * 12,
                                    sensor_orientation=[0.0, 0.0, 0.0, 1.0] * 2 + [0.0] * 4 + [0.0, 0.0, 0.0, 1.0],
                                    position_on_sensor=[0.0] * 9 + [1e306, 0.0, 0.0], position_on_object=[0.0] * 12,
                                    normal_on_object=[0.0, 0.0, 1.0] * 4, normal_force=[1.0, math.nan, 5.0, 5.0]))
        short = RawContactArray(sensor_id=[0], sensor=['x'], normal_force=[5.0])
        short.header.stamp.nanosec = 40_000_000
        raw.publish(short)
        # a step far ahead of the loop: dropped, or every real step after it would be taken for a stale one
        ahead = RawContactArray()
        ahead.header.stamp.sec = 1000
        raw.publish(ahead)
        # the next real step, its one contact pressing with a negative force: answered, without that contact
        pulled = RawContactArray(sensor_id=[0], sensor=['x'], sensor_position=[0.0] * 3,
                                 sensor_orientation=[0.0, 0.0, 0.0, 1.0], position_on_sensor=[0.0] * 3,
                                 position_on_object=[0.0] * 3, normal_on_object=[0.0, 0.0, 1.0], normal_force=[-5.0])
        pulled.header.stamp.nanosec = 80_000_000
        raw.publish(pulled)
        spin(2.0)
        assert vmc.poll() is None and tactile.poll() is None
        assert states == [] and commands == []
        # the three real steps answered, none with a contact
        assert [step.header.stamp.nanosec for step in contacts] == [0, 40_000_000, 80_000_000]
        assert not any(any(step.in_contact) for step in contacts)
        joints.publish(JointState(name=names, position=[0.0] * len(names), velocity=[0.0] * len(names)))
        spin(2.0)
        assert len(states) == 1  # a good state is answered
        stamp = states[0].header.stamp
        nan_target, huge_target = RcpTarget(name=states[0].rcps[0].name), RcpTarget(name=states[0].rcps[0].name)
        nan_target.velocity.x, huge_target.velocity.x = math.nan, 1e200  # a huge one would make NaN commands
        for bad in (RcpTargetArray(targets=[nan_target]), RcpTargetArray(targets=[huge_target]),
                    RcpTargetArray(targets=[RcpTarget(name=huge_target.name)] * 2), RcpTargetArray(mode=7)):
            bad.header.stamp = stamp
            targets.publish(bad)
        spin(1.0)
        assert commands == [] and vmc.poll() is None
        assert 'unknown mode 7' in output_of(vmc)
    finally:
        executor.remove_node(node)
        node.destroy_node()
        for process in (vmc, tactile):
            process.terminate()
            process.wait(timeout=10)


@pytest.mark.timeout(600)
def test_fuzzed_recognition_requests_are_answered_and_the_node_survives(ros):
    import numpy as np
    from std_msgs.msg import Header
    from tactex_common.conversions import cloud_to_msg
    from tactex_interfaces.srv import FitSuperquadric, Recognize, ReconstructSurface
    node, executor = ros
    recognition = start('tactex_recog.recog_node')
    try:
        clients = [node.create_client(kind, name) for kind, name in
                   ((FitSuperquadric, 'fit_superquadric'), (ReconstructSurface, 'reconstruct_surface'),
                    (Recognize, 'recognize'))]
        deadline = time.monotonic() + 60
        while not all(c.service_is_ready() for c in clients) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        # A ready service may not have matched its answer path yet (the first answer can be lost, resend.py): one
        # empty request per service, sent until it is answered, before the fuzzing.
        for client, kind in zip(clients, (FitSuperquadric, ReconstructSurface, Recognize)):
            call_service(executor, client, kind.Request(), 60.0, resend_after=5.0)
        answers = []

        @settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
        # the cloud is float32: its largest finite values, not the float64 extremes of ``anything``
        @given(service=st.integers(0, 2), count=st.integers(0, 60), truncate=st.booleans(), seed=st.integers(0, 1000),
               bad=st.one_of(finite, st.just(math.nan), st.just(math.inf), st.just(0.0), st.just(3e38),
                             st.just(-3e38)))
        def call(service, count, truncate, seed, bad):
            rng = np.random.default_rng(seed)
            points = rng.normal(0.0, 0.05, (count, 3))
            if count:
                points[rng.integers(count)] = bad
            cloud = cloud_to_msg(points, rng.normal(size=(count, 3)), np.zeros(count), np.zeros(count, dtype=int),
                                 Header(frame_id='world'))
            if truncate and count:
                cloud.data = cloud.data[:len(cloud.data) // 2]
            kind = (FitSuperquadric, ReconstructSurface, Recognize)[service]
            response = wait(executor, clients[service].call_async(kind.Request(cloud=cloud)), service, timeout=120)
            answers.append(response.success or bool(response.message))

        call()
        # one contact at float32's far end among good ones: open3d's Poisson killed the node on it (SIGSEGV)
        rng = np.random.default_rng(0)
        points = rng.normal(0.0, 0.05, (60, 3))
        points[5] = 3e38
        far = cloud_to_msg(points, rng.normal(size=(60, 3)), np.zeros(60), np.zeros(60, dtype=int),
                           Header(frame_id='world'))
        for service, kind in ((1, ReconstructSurface), (0, FitSuperquadric)):
            response = wait(executor, clients[service].call_async(kind.Request(cloud=far)), kind, timeout=120)
            assert not response.success and 'beyond 1000 m' in response.message
        assert recognition.poll() is None, output_of(recognition)
        assert len(answers) == 60 and all(answers)  # every request answered: a result or a reason
    finally:
        recognition.terminate()
        recognition.wait(timeout=30)
