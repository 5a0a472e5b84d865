"""Virtual Model Control: RCP velocity targets to joint velocities (pure numpy).

Each RCP target velocity acts as a virtual force F_i at that point; the Jacobian transpose maps the
forces to joint efforts tau = sum_i J_i^T F_i (VMC, Pratt et al.). Every joint is modelled as a viscous
damper whose damping is the sum of its squared Jacobian column norms, so each joint answers its share at
a rate independent of its lever arm: qdot_j = tau_j / D_j. Because several joints (arm, wrist, finger)
serve the same RCP, one global factor then scales qdot so that the realised RCP velocities J qdot match
the targets best in the least-squares sense (never above 1). Finally joints stop short of their limits
and respect their speed limits.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VmcConfig:
    """Tunables of the VMC mapping."""

    limit_margin: float = 0.02     # joints this close to a limit [rad or m] do not move further toward it
    velocity_scale: float = 1.0    # fraction of each joint's URDF velocity limit that may be used


def joint_velocities(jacobians, rcp_velocities, q, lower, upper, velocity_limit, config=VmcConfig()):
    """Joint velocities (nv) realising the RCP target velocities (n×3) through VMC.

    ``jacobians`` is n×3×nv (linear, world-aligned); ``q``, ``lower``, ``upper``, ``velocity_limit`` are nv.
    """
    jacobians = np.asarray(jacobians, dtype=float)
    targets = np.asarray(rcp_velocities, dtype=float)
    efforts = np.einsum('nkj,nk->j', jacobians, targets)
    damping = np.einsum('nkj,nkj->j', jacobians, jacobians)
    qdot = np.divide(efforts, damping, out=np.zeros_like(efforts), where=damping > 1e-12)
    realised = np.einsum('nkj,j->nk', jacobians, qdot)
    power = float(np.sum(realised * realised))
    if power > 1e-18:
        qdot *= float(np.clip(np.sum(realised * targets) / power, 0.0, 1.0))
    qdot[(q <= lower + config.limit_margin) & (qdot < 0.0)] = 0.0
    qdot[(q >= upper - config.limit_margin) & (qdot > 0.0)] = 0.0
    limit = config.velocity_scale * np.asarray(velocity_limit, dtype=float)
    return np.clip(qdot, -limit, limit)


def homing_velocities(q, q_home, velocity_limit, gain, config=VmcConfig()):
    """Joint-space return to ``q_home`` (large reconfiguration): qdot = gain (q_home - q), speed-limited."""
    limit = config.velocity_scale * np.asarray(velocity_limit, dtype=float)
    return np.clip(gain * (np.asarray(q_home, dtype=float) - np.asarray(q, dtype=float)), -limit, limit)


def viewpoint_overrides(joint_names, names, positions):
    """Per viewpoint 1, 2, ... a dict joint index -> value, from ``names`` and the concatenated ``positions``.

    Raises ValueError naming the offending input when a name is unknown or the counts do not fit.
    """
    unknown = sorted(set(names) - set(joint_names))
    if unknown:
        raise ValueError(f"parameter 'viewpoint_joint_names' names unknown joints {unknown}")
    if len(positions) and (not names or len(positions) % len(names)):
        raise ValueError(f"parameter 'viewpoint_joint_positions' has {len(positions)} values, not a multiple of "
                         f"the {len(names)} viewpoint_joint_names")
    if not np.all(np.isfinite(positions)):
        raise ValueError("parameter 'viewpoint_joint_positions' holds NaN or infinite values")
    if not names:
        return []
    indices = [list(joint_names).index(n) for n in names]
    return [dict(zip(indices, map(float, positions[i:i + len(names)]))) for i in range(0, len(positions), len(names))]


def viewpoint_configuration(q_initial, overrides, viewpoint):
    """Joint configuration of ``viewpoint`` (0: ``q_initial``; taken modulo the number of viewpoints)."""
    q = np.array(q_initial, dtype=float)
    index = viewpoint % (len(overrides) + 1)
    if index:
        for joint, value in overrides[index - 1].items():
            q[joint] = value
    return q
