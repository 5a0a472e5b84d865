"""Start the tactex graph from Python, explore an object, then ask its grasp node from a node of your own.

    .venv/bin/python examples/explore_and_grasp.py [--object box] [--sim-time 60] [--seed 1] [--top 3]

``run_exploration`` starts every node in a ROS domain of its own (``run.domain_id``), explores, finalises the bag
and calls ``hold`` with the rest of the graph still up; the graph stops when ``hold`` returns. Here ``hold`` starts a
node of ours in that domain and calls ``get_grasp_affordances`` with an empty request, which ranks the graph's
latest ``contact_cloud``: the final oriented point set of the exploration.
"""

import argparse
import sys

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from tactex_bringup.arguments import positive_int32
from tactex_bringup.orchestrator import ExploreOptions, GraphError, run_exploration
from tactex_common.resend import resend_until_answered
from tactex_interfaces.srv import GetGraspAffordances


class GraspClient(Node):
    """A user's node: one client of the graph's grasp service."""

    def __init__(self, context, namespace):
        super().__init__('grasp_client', namespace=namespace, context=context)
        self.client = self.create_client(GetGraspAffordances, 'get_grasp_affordances')

    def request(self, executor, max_results, timeout=30.0):
        """Rank the graph's latest point set; return the service's response.

        The request is sent again every 10 s until answered: Fast DDS can drop the answer to a request sent the
        moment a client has discovered the service (``tactex_common.resend``).
        """
        if not self.client.wait_for_service(timeout_sec=timeout):
            raise RuntimeError('get_grasp_affordances is not available')
        request = GetGraspAffordances.Request(max_results=max_results)
        return resend_until_answered(lambda: self.client.call_async(request),
                                     lambda period: executor.spin_once(timeout_sec=period), 10.0, timeout,
                                     'get_grasp_affordances')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--object', default='box')
    parser.add_argument('--sim-time', type=float, default=60.0)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--top', type=positive_int32, default=3, help='affordances to ask for')
    parser.add_argument('--bag', help='bag directory to create (default bags/<object>-seed<N>-<time>)')
    args = parser.parse_args()

    try:
        options = ExploreOptions(object=args.object, sim_time=args.sim_time, seed=args.seed, bag=args.bag)
    except ValueError as error:  # names the bad option
        parser.error(str(error))
    answers = []

    def ask_for_grasps(run, summary):
        # called with the graph still up, after the exploration
        print(f'explored {summary["sim_time_s"]} s of sim time: {summary["contacts"]} contacts, coverage@5mm '
              f'{summary["coverage_5mm"]}, ROS_DOMAIN_ID {run.domain_id}')
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=run.domain_id)
        node = GraspClient(context, options.namespace)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:
            answers.append(node.request(executor, args.top))
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=context)

    try:
        summary = run_exploration(options, hold=ask_for_grasps)  # the graph stops when ask_for_grasps returns
    except (GraphError, RuntimeError, TimeoutError) as error:  # a node died, or the service did not answer
        print(f'explore_and_grasp: {error}', file=sys.stderr)
        return 1
    response = answers[0]
    print(f'bag {summary["bag"]}')
    print(f'grasp service: {response.message}')
    if response.success and not response.affordances:
        print('  no pair of opposing faces yet: explore longer (--sim-time)')
    for rank, affordance in enumerate(response.affordances, start=1):
        a, b = affordance.grasp_point_a, affordance.grasp_point_b
        print(f'  {rank}. score {affordance.score:.2f}, width {affordance.width * 1000:.0f} mm, thumb at '
              f'({a.x:.3f}, {a.y:.3f}, {a.z:.3f}) m, fingers at ({b.x:.3f}, {b.y:.3f}, {b.z:.3f}) m')
    return 0 if response.success else 1


if __name__ == '__main__':
    raise SystemExit(main())
