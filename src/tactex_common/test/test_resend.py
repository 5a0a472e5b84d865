"""resend_until_answered against in-process servers that leave the first requests unanswered."""

import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from tactex_common.resend import resend_until_answered
from tactex_common.domains import DomainLease
from tactex_interfaces.action import Explore
from tactex_interfaces.srv import GetGraspAffordances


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


def wait_until(ready, spin):
    for _ in range(600):
        if ready():
            return
        spin(0.05)
    pytest.fail('the in-process server was not discovered')


@pytest.mark.parametrize('unanswered', [0, 2])
def test_an_unanswered_goal_is_sent_again_until_one_is_answered(graph, unanswered):
    server_node, client_node, spin = graph
    server = explore_server(server_node, unanswered)
    client = ActionClient(client_node, Explore, 'explore')
    wait_until(client.server_is_ready, spin)
    handle = resend_until_answered(lambda: client.send_goal_async(Explore.Goal(sim_time_budget=7.0)), spin,
                                   0.5, 20.0, 'Explore goal')
    assert handle.accepted
    assert server.requests == [7.0] * (unanswered + 1)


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
                                     0.5, 20.0, 'grasp service')
    assert response.message == 'answer 2' and server.requests == [3, 3]


def test_requests_that_stay_unanswered_raise_timeout_error_naming_how_many_were_sent(graph):
    server_node, client_node, spin = graph
    server = explore_server(server_node, unanswered=100)
    client = ActionClient(client_node, Explore, 'explore')
    wait_until(client.server_is_ready, spin)
    with pytest.raises(TimeoutError, match=r'^3 Explore goal requests went unanswered for 1 s'):
        resend_until_answered(lambda: client.send_goal_async(Explore.Goal()), spin, 0.45, 1.2, 'Explore goal')
    for _ in range(100):  # the last request may still be on its way
        spin(0.05)
    assert len(server.requests) == 3
