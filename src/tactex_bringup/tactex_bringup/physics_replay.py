"""The physics alone, the baseline of the lockstep's real-time factor: a recorded run's joint commands replayed
through a bare HandSimulation in this process, in the order the sim node applied them (pure: no ROS).

The world is deterministic and the lockstep applies every command to a known step, so the replay reproduces the
recorded joint positions exactly; its time per control step is what the physics costs without the graph.
"""

from pathlib import Path
import time

from rosbags.typesys import Stores, get_typestore
import yaml

from tactex_bringup.bag_io import topic_messages
from tactex_common.conversions import ns_from_time
from tactex_sim.simulation import HandSimulation, command_velocities, physics_config

JOINT_STATE = 'sensor_msgs/msg/JointState'


def sim_parameters(bag):
    """The sim node's parameters of a recorded run: the node parameter file's (logs/params.yaml), then the run's
    own (logs/run_params.yaml) over them; in each file the sections for every node ('/**') before the sim's
    ('/**/sim', '/<namespace>/sim'). ValueError when a file is missing."""
    parameters = {}
    for name in ('params.yaml', 'run_params.yaml'):
        path = Path(bag) / 'logs' / name
        if not path.is_file():
            raise ValueError(f'bag {bag} has no logs/{name} (recorded before parameter files were kept?)')
        sections = yaml.safe_load(path.read_text()) or {}
        for key in sorted((k for k in sections if k == '/**' or k.endswith('/sim')), key=lambda k: k != '/**'):
            parameters.update((sections[key] or {}).get('ros__parameters') or {})
    return parameters


def replay_physics(bag):
    """Replay the bag's joint_commands through a new HandSimulation built from the run's sim parameters.

    A command is applied only when the sim node accepts it (simulation.command_velocities). Returns
    {'steps': commands applied, 'physics_ms_per_step': wall ms per control step of applying a command, stepping
    and reading the joint states and contacts (the sim node's work but its messages), 'real_time_factor': the
    control period over that (the bound physics alone sets; None without steps), 'max_state_error': the largest
    |replayed - recorded| joint position of any recorded step (0.0: the replay is the run), 'compared_states': how
    many recorded joint states it was taken over}.
    """
    parameters = sim_parameters(bag)
    config = physics_config(parameters)
    home = {name: position for name, position in zip(parameters.get('home_joint_names', []),
                                                         parameters.get('home_joint_positions', [])) if name}
    store = get_typestore(Stores.ROS2_JAZZY)
    recorded = {ns_from_time(msg.header.stamp): dict(zip(msg.name, msg.position))
                for msg in topic_messages(bag, 'joint_states', store, JOINT_STATE)}
    sim = HandSimulation(parameters['urdf_path'], parameters['object_mesh'], parameters['object_scale'],
                         parameters['object_position'], parameters['object_orientation'], home, config)
    try:
        period_ns = sim.control_period_ns  # as the sim node stamps its steps
        index = {name: i for i, name in enumerate(sim.joint_names)}
        pipelined = parameters.get('pipelined', True)
        steps, error, elapsed, compared = 0, 0.0, 0.0, 0
        if pipelined:  # the world runs one step ahead, under the zero command (simulation.Lockstep)
            sim.step()
        for command in topic_messages(bag, 'joint_commands', store, JOINT_STATE):
            velocities, _ = command_velocities(ns_from_time(command.header.stamp), steps * period_ns, command.name,
                                               command.velocity, index)
            if velocities is None:
                continue  # the sim node dropped it too
            started = time.perf_counter()
            if pipelined:  # the next state is out before the command is applied
                positions = sim.joint_state()[0]
            sim.command(velocities)
            sim.step()
            if not pipelined:
                positions = sim.joint_state()[0]
            sim.sensor_contacts()
            elapsed += time.perf_counter() - started
            steps += 1
            state = recorded.get(steps * period_ns)
            if state is not None:
                compared += 1
                error = max([error] + [abs(positions[index[name]] - value) for name, value in state.items()
                                       if name in index])
    finally:
        sim.close()
    per_step = elapsed / steps if steps else None
    return {'steps': steps, 'physics_ms_per_step': 1e3 * per_step if steps else None,
            'real_time_factor': period_ns / 1e9 / per_step if steps else None,
            'max_state_error': float(error), 'compared_states': compared}
