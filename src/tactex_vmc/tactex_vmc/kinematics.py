"""Forward kinematics and linear Jacobians of the hand's control-point frames, with pinocchio.

Pure: reads a URDF, knows nothing of ROS or of how the URDF was made. Joint vectors are in pinocchio order
(``HandKinematics.joint_names``); ``index_of`` maps any other ordering onto it.
"""

import pathlib

import numpy as np
import pinocchio as pin


class HandKinematics:
    """Kinematic model of a fixed-base robot whose movable joints are all 1-DOF (revolute or prismatic).

    ``frame_names`` are the frames (links or fixed-joint children, e.g. sensor links) whose positions and
    Jacobians ``forward`` returns, in that order.
    """

    def __init__(self, urdf_path, frame_names):
        path = pathlib.Path(urdf_path)
        if not path.is_file():
            raise FileNotFoundError(f'URDF not found: {path}')
        self.model = pin.buildModelFromUrdf(str(path))
        self._data = self.model.createData()
        multi_dof = [name for name, joint in zip(self.model.names[1:], self.model.joints[1:])
                     if joint.nq != 1 or joint.nv != 1]
        if multi_dof:
            raise ValueError(f'joints {multi_dof} are not 1-DOF revolute/prismatic (continuous, floating?)')
        self.joint_names = list(self.model.names[1:])
        self.lower = np.array(self.model.lowerPositionLimit)
        self.upper = np.array(self.model.upperPositionLimit)
        self.velocity_limit = np.array(self.model.velocityLimit)
        self.frame_names = list(frame_names)
        unknown = [name for name in self.frame_names if not self.model.existFrame(name)]
        if unknown:
            raise ValueError(f'unknown frame(s) {unknown} in {path.name}')
        self._frame_ids = [self.model.getFrameId(name) for name in self.frame_names]
        self._joint_index = {name: index for index, name in enumerate(self.joint_names)}

    @property
    def nq(self):
        """Number of joint coordinates (equal to the number of velocities)."""
        return self.model.nq

    def index_of(self, names):
        """Indices into the internal joint order of the joints ``names``; ValueError names unknown joints."""
        unknown = [name for name in names if name not in self._joint_index]
        if unknown:
            raise ValueError(f'unknown joint(s) {unknown}; known: {self.joint_names}')
        return np.array([self._joint_index[name] for name in names], dtype=int)

    def forward(self, q):
        """Return (positions (n_frames, 3), linear Jacobians (n_frames, 3, nv)) at joint vector ``q``.

        Positions are in the world frame; Jacobians map joint velocities to frame-origin velocities expressed
        in world axes (LOCAL_WORLD_ALIGNED).
        """
        q = self._checked(q)
        # One pass computes kinematics and all joint Jacobians; frame Jacobians are then cheap look-ups.
        pin.computeJointJacobians(self.model, self._data, q)
        pin.updateFramePlacements(self.model, self._data)
        positions = np.empty((len(self._frame_ids), 3))
        jacobians = np.empty((len(self._frame_ids), 3, self.model.nv))
        for row, frame_id in enumerate(self._frame_ids):
            positions[row] = self._data.oMf[frame_id].translation
            jacobians[row] = pin.getFrameJacobian(self.model, self._data, frame_id,
                                                  pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        return positions, jacobians

    def positions(self, q):
        """World positions (n_frames, 3) of the frames at ``q``."""
        pin.framesForwardKinematics(self.model, self._data, self._checked(q))
        return np.array([self._data.oMf[frame_id].translation for frame_id in self._frame_ids]).reshape(-1, 3)

    def _checked(self, q):
        q = np.asarray(q, dtype=float)
        if q.shape != (self.model.nq,):
            raise ValueError(f'q must have shape ({self.model.nq},), got {q.shape}')
        return q
