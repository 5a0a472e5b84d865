"""send_goal_resending against an in-process Explore server that leaves chosen goals unanswered."""

import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from tactex_bringup.orchestrator import send_goal_resending
from tactex_common.domains import DomainLease
from tactex_interfaces.action import Explore


class _Server:
    """An Explore server that never answers the first ``unanswered`` goal requests, as when Fast DDS drops the
    answer; it answers (accepts) the rest and records every request's budget. Its callbacks are reentrant, so
    a request left unanswered does not hold the next one back."""

    def __init__(self, node, unanswered):
        self.unanswered, self.requests = unanswered, []
        self.server = ActionServer(node, Explore, 'explore', execute_callback=lambda _: Explore.Result(),
                                   goal_callback=self._on_goal, callback_group=ReentrantCallbackGroup())

    async def _on_goal(self, goal):
        self.requests.append(goal.sim_time_budget)
        if len(self.requests) <= self.unanswered:
            await Future()  # never done: rclpy never sends this request's answer
        return GoalResponse.ACCEPT


@pytest.fixture
def graph():
    """(server node, client, spin) in a context and ROS domain of this test's own."""
    with DomainLease() as lease:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=lease.domain_id)
        server_node, client_node = (Node(name, context=context) for name in ('server', 'client'))
        executor = SingleThreadedExecutor(context=context)
        for node in (server_node, client_node):
            executor.add_node(node)
        client = ActionClient(client_node, Explore, 'explore')
        try:
            yield server_node, client, lambda period: executor.spin_once(timeout_sec=period)
        finally:
            executor.shutdown()
            server_node.destroy_node()
            client_node.destroy_node()
            rclpy.try_shutdown(context=context)


def wait_for_server(client, spin):
    for _ in range(600):
        if client.server_is_ready():
            return
        spin(0.05)
    pytest.fail('the in-process Explore server was not discovered')


@pytest.mark.parametrize('unanswered', [0, 2])
def test_an_unanswered_goal_is_sent_again_until_one_is_answered(graph, unanswered):
    server_node, client, spin = graph
    server = _Server(server_node, unanswered)
    wait_for_server(client, spin)
    handle = send_goal_resending(client, Explore.Goal(sim_time_budget=7.0), spin, resend_after=0.5, timeout=20.0)
    assert handle.accepted
    assert server.requests == [7.0] * (unanswered + 1)


def test_goals_that_stay_unanswered_raise_timeout_error_naming_how_many_were_sent(graph):
    server_node, client, spin = graph
    server = _Server(server_node, unanswered=100)
    wait_for_server(client, spin)
    with pytest.raises(TimeoutError, match=r'^3 Explore goal requests went unanswered for 1 s'):
        send_goal_resending(client, Explore.Goal(), spin, resend_after=0.45, timeout=1.2)
    for _ in range(100):  # the last request may still be on its way
        spin(0.05)
    assert len(server.requests) == 3
