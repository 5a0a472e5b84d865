"""resend_until_answered: its timing against a fake clock, then against in-process servers that leave the
first requests unanswered."""

import time

import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from tactex_common.domains import DomainLease
from tactex_common.resend import resend_until_answered
from tactex_interfaces.action import Explore
from tactex_interfaces.srv import GetGraspAffordances


class _FakeFuture:
    """A future that the fake world below answers."""

    def __init__(self):
        self.answer, self.cancelled = None, False

    def done(self):
        return self.answer is not None

    def result(self):
        return self.answer

    def cancel(self):
        self.cancelled = True


class _World:
    """A fake clock, a ``send`` that records each request's future and send time, and a ``spin`` that advances the
    clock by one tick (1/8 s, exact in binary, whatever period it is asked for) and answers request ``k``
    (0-based) at ``answers[k]`` s."""

    tick = 0.125

    def __init__(self, answers=None):
        self.now, self.answers, self.futures, self.sent_at = 0.0, answers or {}, [], []

    def send(self):
        self.futures.append(_FakeFuture())
        self.sent_at.append(self.now)
        return self.futures[-1]

    def clock(self):
        return self.now

    def spin(self, _period):
        self.now += self.tick
        for k, future in enumerate(self.futures):
            if k in self.answers and self.now >= self.answers[k]:
                future.answer = f'answer {k}'


def test_a_request_is_sent_again_every_period_and_the_others_are_cancelled_once_one_is_answered():
    world = _World({2: 2.5})
    assert resend_until_answered(world.send, world.spin, 1.0, 10.0, 'test', world.clock) == 'answer 2'
    assert world.sent_at == [0.0, 1.0, 2.0]
    assert [f.cancelled for f in world.futures] == [True, True, False]


def test_the_earliest_sent_of_two_answered_requests_wins():
    world = _World({0: 1.5, 1: 1.5})
    assert resend_until_answered(world.send, world.spin, 1.0, 10.0, 'test', world.clock) == 'answer 0'


def test_an_answer_in_the_last_spin_before_the_deadline_or_a_resend_counts():
    world = _World({0: 1.0})
    assert resend_until_answered(world.send, world.spin, 1.0, 1.0, 'test', world.clock) == 'answer 0'
    assert len(world.futures) == 1  # not sent again at the resend time the answer came with


def test_requests_that_stay_unanswered_raise_timeout_error_naming_how_many_and_are_cancelled():
    world = _World()
    with pytest.raises(TimeoutError, match=r'^3 test requests went unanswered for 2 s$'):
        resend_until_answered(world.send, world.spin, 0.75, 2.0, 'test', world.clock)
    assert world.sent_at == [0.0, 0.75, 1.5] and all(f.cancelled for f in world.futures)


@pytest.mark.parametrize('resend_after, timeout', [(0.0, 1.0), (1.0, 0.0), (-1.0, 1.0), (float('nan'), 1.0)])
def test_a_period_or_timeout_that_is_not_positive_is_refused(resend_after, timeout):
    world = _World()
    with pytest.raises(ValueError, match='must be positive'):
        resend_until_answered(world.send, world.spin, resend_after, timeout, 'test', world.clock)
    assert not world.futures


class _Unanswering:
    """Leaves the first ``unanswered`` requests unanswered, as when Fast DDS drops the answer, and records every
    request. The servers' callbacks are reentrant, so a request left unanswered does not hold the next back."""

    def __init__(self, unanswered):
        self.unanswered, self.requests = unanswered, []

    async def take(self, request):
        self.requests.append(request)
        if len(self.requests) <= self.unanswered:
            await Future()  # never done: rclpy never sends this request's answer


@pytest.fixture
def graph():
    """(server node, client node, spin) in a context and ROS domain of this test's own."""
    with DomainLease() as lease:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=lease.domain_id)
        server_node, client_node = (Node(name, context=context) for name in ('server', 'client'))
        executor = SingleThreadedExecutor(context=context)
        for node in (server_node, client_node):
            executor.add_node(node)
        try:
            yield server_node, client_node, lambda period: executor.spin_once(timeout_sec=period)
        finally:
            executor.shutdown()
            server_node.destroy_node()
            client_node.destroy_node()
            rclpy.try_shutdown(context=context)


def explore_server(node, unanswered):
    """An Explore server that accepts every goal it answers; returns its _Unanswering."""
    server = _Unanswering(unanswered)

    async def on_goal(goal):
        await server.take(goal.sim_time_budget)
        return GoalResponse.ACCEPT

    server.action_server = ActionServer(node, Explore, 'explore', execute_callback=lambda _: Explore.Result(),
                                        goal_callback=on_goal, callback_group=ReentrantCallbackGroup())
    return server


def wait_until(ready, spin, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not ready():
        assert time.monotonic() < deadline, 'timed out'
        spin(0.05)


# The in-process answers take milliseconds, but a loaded machine may send a request once more than the test asks
# for; so the checks below are on the first requests and on the count the error names.
@pytest.mark.parametrize('unanswered', [0, 2])
def test_an_unanswered_goal_is_sent_again_until_one_is_answered(graph, unanswered):
    server_node, client_node, spin = graph
    server = explore_server(server_node, unanswered)
    client = ActionClient(client_node, Explore, 'explore')
    wait_until(client.server_is_ready, spin)
    handle = resend_until_answered(lambda: client.send_goal_async(Explore.Goal(sim_time_budget=7.0)), spin,
                                   1.0, 30.0, 'Explore goal')
    assert handle.accepted
    assert server.requests[:unanswered + 1] == [7.0] * (unanswered + 1)


def test_an_unanswered_service_request_is_sent_again_and_the_first_answer_returned(graph):
    server_node, client_node, spin = graph
    server = _Unanswering(unanswered=1)

    async def on_request(request, response):
        await server.take(request.max_results)
        response.message = f'answer {len(server.requests)}'
        return response

    server_node.create_service(GetGraspAffordances, 'grasps', on_request, callback_group=ReentrantCallbackGroup())
    client = client_node.create_client(GetGraspAffordances, 'grasps')
    wait_until(client.service_is_ready, spin)
    response = resend_until_answered(lambda: client.call_async(GetGraspAffordances.Request(max_results=3)), spin,
                                     1.0, 30.0, 'grasp service')
    assert response.message == 'answer 2' and server.requests[:2] == [3, 3]


def test_requests_that_stay_unanswered_raise_timeout_error_naming_how_many_were_sent(graph):
    server_node, client_node, spin = graph
    server = explore_server(server_node, unanswered=100)
    client = ActionClient(client_node, Explore, 'explore')
    wait_until(client.server_is_ready, spin)
    with pytest.raises(TimeoutError, match=r'^\d+ Explore goal requests went unanswered for 2 s$') as error:
        resend_until_answered(lambda: client.send_goal_async(Explore.Goal()), spin, 0.5, 2.0, 'Explore goal')
    sent = int(str(error.value).split()[0])
    assert sent >= 2
    wait_until(lambda: len(server.requests) >= sent, spin, timeout=10.0)  # the last may still be on its way
    assert len(server.requests) == sent
