"""The physics alone, the baseline of the lockstep's real-time factor: a recorded run's joint commands replayed
through a bare HandSimulation in this process, in the order the sim node applied them (pure: no ROS).

The world is deterministic and the lockstep applies every command to a known step, so the replay reproduces the
recorded joint states exactly; its time per control step is what the physics costs without the graph.
"""

from pathlib import Path
import time

import numpy as np
import yaml

from tactex_bringup.bag_io import read_messages_rosbags
from tactex_sim.simulation import HandSimulation, PhysicsConfig


def sim_parameters(bag):
    """The sim node's parameters of a recorded run: those of the node parameter file (logs/params.yaml), then
    the run's own (logs/run_params.yaml) over them, as the node received them. ValueError when a file is missing."""
    parameters = {}
    for name in ('params.yaml', 'run_params.yaml'):
        path = Path(bag) / 'logs' / name
        if not path.is_file():
            raise ValueError(f'bag {bag} has no logs/{name} (recorded before parameter files were kept?)')
        parameters.update(yaml.safe_load(path.read_text()).get('/**/sim', {}).get('ros__parameters', {}))
    return parameters


def replay_physics(bag):
    """Replay the bag's joint_commands through a new HandSimulation built from the run's sim parameters.

    Returns {'steps': commands replayed, 'physics_ms_per_step': wall ms per control step of applying a command,
    stepping and reading the joint states and contacts (the sim node's work but its messages),
    'real_time_factor': the control period over that (the bound physics alone sets), 'max_state_error': the
    largest |replayed - recorded| joint position of any step (0.0: the replay is the run)}.
    """
    parameters = sim_parameters(bag)
    defaults = PhysicsConfig()
    config = PhysicsConfig(time_step=parameters.get('time_step', defaults.time_step),
                           substeps=parameters.get('substeps', defaults.substeps),
                           solver_iterations=parameters.get('solver_iterations', defaults.solver_iterations),
                           gravity=parameters.get('gravity', defaults.gravity),
                           sensor_friction=parameters.get('hand_friction', defaults.sensor_friction),
                           object_friction=parameters.get('object_friction', defaults.object_friction),
                           object_collision=parameters.get('object_collision', defaults.object_collision),
                           collision_faces=parameters.get('collision_faces', defaults.collision_faces))
    home = {name: position for name, position in zip(parameters.get('home_joint_names', []),
                                                         parameters.get('home_joint_positions', [])) if name}
    commands, states = [], []
    for topic, _, _, msg in read_messages_rosbags(bag):
        if topic.endswith('/joint_commands'):
            commands.append(msg)
        elif topic.endswith('/joint_states'):
            states.append(msg)
    sim = HandSimulation(parameters['urdf_path'], parameters['object_mesh'], parameters['object_scale'],
                         parameters['object_position'], parameters['object_orientation'], home, config)
    try:
        index = {name: i for i, name in enumerate(sim.joint_names)}
        pipelined = parameters.get('pipelined', True)
        error, elapsed = 0.0, 0.0
        if pipelined:  # the world runs one step ahead, under the zero command (simulation.Lockstep)
            sim.step()
        for k, command in enumerate(commands):
            velocities = np.zeros(len(sim.joint_names))
            velocities[[index[name] for name in command.name]] = command.velocity
            started = time.perf_counter()
            if pipelined:  # state k + 1 is out before command k is applied
                positions = sim.joint_state()[0]
            sim.command(velocities)
            sim.step()
            if not pipelined:
                positions = sim.joint_state()[0]
            sim.sensor_contacts()
            elapsed += time.perf_counter() - started
            if k + 1 < len(states):
                recorded = np.zeros(len(sim.joint_names))
                recorded[[index[name] for name in states[k + 1].name]] = states[k + 1].position
                error = max(error, float(np.abs(positions - recorded).max()))
    finally:
        sim.close()
    per_step = elapsed / max(len(commands), 1)
    return {'steps': len(commands), 'physics_ms_per_step': 1e3 * per_step,
            'real_time_factor': config.time_step * config.substeps / per_step if per_step > 0 else None,
            'max_state_error': error}
