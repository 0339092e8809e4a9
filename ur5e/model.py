"""The UR5e as a Drake MultibodyPlant, built from the published DH parameters.

Frames follow UR's standard DH convention: the plant's world frame is the DH base frame
(z up along joint 1) and ``tool0`` is DH frame 6, the flange, so at q = 0 tool0 sits at
(-0.8172, -0.2329, 0.0628) m. Body ``link_i`` carries DH frame i as its body frame; joint
i turns about z of DH frame i-1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Cylinder, SceneGraph, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    Frame,
    JacobianWrtVariable,
    ModelInstanceIndex,
    MultibodyForces,
    RevoluteJoint,
    RigidBody,
    RotationalInertia,
    SpatialInertia,
)
from pydrake.systems.framework import DiagramBuilder

from ur5e.bounds import torque_bounds
from ur5e.errors import InverseKinematicsError, JointVectorError, ModelError
from ur5e.geometry import PAYLOAD_ORANGE, base_visuals, cylinder_pose, link_visuals
from ur5e.parameters import (
    DH_TABLE,
    EFFORT_LIMITS_NM,
    JOINT_NAMES,
    LINK_INERTIALS,
    LINK_NAMES,
    NUM_JOINTS,
    POSITION_LIMITS_RAD,
    SPEED_LIMITS_RAD_S,
    LinkInertial,
)

MODEL_INSTANCE_NAME = "ur5e"
TOOL_FRAME_NAME = "tool0"


@dataclass(frozen=True)
class UR5eHandles:
    """What :func:`build_ur5e` added to a plant, by Drake index and name."""

    model_instance: ModelInstanceIndex
    base_body_name: str
    link_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    tool_frame_name: str
    payload_kg: float
    payload_p_TP_m: tuple[float, float, float]


def dh_transform(theta_rad: float, d_m: float, a_m: float, alpha_rad: float) -> RigidTransform:
    """``X_{i-1,i} = Rz(theta) Tz(d) Tx(a) Rx(alpha)`` as a Drake RigidTransform."""
    return RigidTransform(RotationMatrix.MakeZRotation(theta_rad), [0.0, 0.0, 0.0]) @ \
        RigidTransform(RotationMatrix.MakeXRotation(alpha_rad), [a_m, 0.0, d_m])


def _validate_payload(payload_kg: float, payload_p_TP_m: tuple[float, float, float]) -> None:
    if not np.isfinite(payload_kg) or payload_kg < 0.0:
        raise ModelError(
            f"payload_kg must be finite and >= 0, got {payload_kg!r}",
            name="payload_kg", value=payload_kg,
        )
    p = np.asarray(payload_p_TP_m, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ModelError(
            f"payload_p_TP_m must be 3 finite numbers [m], got {payload_p_TP_m!r}",
            name="payload_p_TP_m", value=payload_p_TP_m,
        )


def _register_cylinders(plant: MultibodyPlant, body: RigidBody, cylinders) -> None:
    for cylinder in cylinders:
        R, p = cylinder_pose(cylinder)
        plant.RegisterVisualGeometry(
            body, RigidTransform(RotationMatrix(R), p),
            Cylinder(cylinder.radius_m, cylinder.length_m), cylinder.name,
            np.array(cylinder.rgba),
        )


def _rotational_inertia(inertial: LinkInertial) -> RotationalInertia:
    """Drake's tensor about the centre of mass, in the body (DH) frame's axes."""
    ixx, ixy, ixz, iyy, iyz, izz = inertial.I_LCm_kgm2
    return RotationalInertia(ixx, iyy, izz, ixy, ixz, iyz)


def build_ur5e(
    plant: MultibodyPlant,
    payload_kg: float = 0.0,
    payload_p_TP_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> UR5eHandles:
    """Add the UR5e (and an optional point-mass payload) to an unfinalized plant.

    ``payload_p_TP_m`` is the payload's position in tool0 [m]; the default puts the point
    mass at the flange origin. Visual geometry is registered when the plant has a
    SceneGraph. The caller finalizes the plant.
    """
    _validate_payload(payload_kg, payload_p_TP_m)
    instance = plant.AddModelInstance(MODEL_INSTANCE_NAME)
    with_visuals = plant.geometry_source_is_registered()

    base = plant.AddRigidBody(
        "base_link", instance,
        SpatialInertia.MakeFromCentralInertia(4.0, [0, 0, 0.03],
                                              RotationalInertia(0.0061, 0.0061, 0.0112)),
    )
    plant.WeldFrames(plant.world_frame(), base.body_frame(), RigidTransform())
    if with_visuals:
        _register_cylinders(plant, base, base_visuals())

    parent_frame: Frame = base.body_frame()
    for i, (row, inertial) in enumerate(zip(DH_TABLE, LINK_INERTIALS)):
        body = plant.AddRigidBody(
            LINK_NAMES[i], instance,
            SpatialInertia.MakeFromCentralInertia(
                inertial.mass_kg, np.array(inertial.p_LCm_m),
                _rotational_inertia(inertial),
            ),
        )
        # The joint frame M on link i: X_{i-1,i} = Rz(theta) * X_M_i, so X_i_M is the
        # inverse of the constant part Tz(d) Tx(a) Rx(alpha).
        X_LinkM = dh_transform(0.0, row.d_m, row.a_m, row.alpha_rad).inverse()
        frame_M = plant.AddFrame(FixedOffsetFrame(f"{JOINT_NAMES[i]}_child", body.body_frame(),
                                                  X_LinkM))
        joint = plant.AddJoint(RevoluteJoint(JOINT_NAMES[i], parent_frame, frame_M,
                                             [0.0, 0.0, 1.0]))
        joint.set_position_limits([-POSITION_LIMITS_RAD[i]], [POSITION_LIMITS_RAD[i]])
        joint.set_velocity_limits([-SPEED_LIMITS_RAD_S[i]], [SPEED_LIMITS_RAD_S[i]])
        plant.AddJointActuator(f"{JOINT_NAMES[i]}_motor", joint, float(EFFORT_LIMITS_NM[i]))
        if with_visuals:
            _register_cylinders(plant, body, link_visuals(i))
        parent_frame = body.body_frame()

    flange_body = plant.GetBodyByName(LINK_NAMES[-1], instance)
    plant.AddFrame(FixedOffsetFrame(TOOL_FRAME_NAME, flange_body.body_frame(), RigidTransform()))
    if payload_kg > 0.0:
        payload = plant.AddRigidBody(
            "payload", instance,
            SpatialInertia.MakeFromCentralInertia(payload_kg, [0.0, 0.0, 0.0],
                                                  RotationalInertia(0.0, 0.0, 0.0)),
        )
        plant.WeldFrames(flange_body.body_frame(), payload.body_frame(),
                         RigidTransform(np.asarray(payload_p_TP_m, dtype=float)))
        if with_visuals:
            plant.RegisterVisualGeometry(payload, RigidTransform(), Sphere(0.035), "payload",
                                         np.array(PAYLOAD_ORANGE))
    # _validate_payload made sure payload_p_TP_m is 3 finite numbers.
    px, py, pz = (float(x) for x in payload_p_TP_m)
    return UR5eHandles(
        model_instance=instance,
        base_body_name="base_link",
        link_names=LINK_NAMES,
        joint_names=JOINT_NAMES,
        tool_frame_name=TOOL_FRAME_NAME,
        payload_kg=float(payload_kg),
        payload_p_TP_m=(px, py, pz),
    )


def add_ur5e(
    builder: DiagramBuilder,
    payload_kg: float = 0.0,
    time_step_s: float = 0.0,
    payload_p_TP_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> tuple[MultibodyPlant, SceneGraph, UR5eHandles]:
    """Add a finalized UR5e plant with its SceneGraph (visuals registered) to a builder."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step_s)
    handles = build_ur5e(plant, payload_kg, payload_p_TP_m)
    plant.Finalize()
    return plant, scene_graph, handles


def _joint_vector(name: str, value: object, n: int = NUM_JOINTS) -> np.ndarray:
    """A (n,) float vector, or JointVectorError naming the argument."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise JointVectorError(f"{name} must be {n} numbers, got {value!r}", name=name,
                               value=value) from exc
    v = array.reshape(-1)
    if v.shape != (n,):
        raise JointVectorError(f"{name} must have {n} entries, got shape {array.shape}",
                               name=name, value=value)
    if not np.all(np.isfinite(v)):
        bad = int(np.flatnonzero(~np.isfinite(v))[0])
        raise JointVectorError(f"{name}[{bad}] is not finite ({v[bad]})", name=name,
                               value=value)
    return v


class UR5eModel:
    """Kinematics and rigid-body dynamics of one UR5e (with its payload) through Drake.

    Joint vectors are (6,) [rad], [rad/s], [rad/s^2]; torques (6,) [N m]. Poses are
    ``X_BT``: tool0 in the base frame, as 4x4 homogeneous matrices [m].
    """

    def __init__(self, plant: MultibodyPlant, handles: UR5eHandles) -> None:
        if not plant.is_finalized():
            raise ModelError("the plant must be finalized", name="plant", value=plant)
        self.plant = plant
        self.handles = handles
        self._context = plant.CreateDefaultContext()
        self._tool_frame = plant.GetFrameByName(TOOL_FRAME_NAME, handles.model_instance)
        self._base_frame = plant.GetBodyByName(handles.base_body_name,
                                               handles.model_instance).body_frame()
        self._no_forces = MultibodyForces(plant)
        self._zeros = np.zeros(NUM_JOINTS)
        self.torque_bounds = torque_bounds(handles.payload_kg, handles.payload_p_TP_m)

    @property
    def payload_kg(self) -> float:
        """Mass of the point payload at the flange [kg]."""
        return self.handles.payload_kg

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.handles.joint_names

    def _set_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        self.plant.SetPositions(self._context, q)
        self.plant.SetVelocities(self._context, qd)

    def pose(self, q: object) -> RigidTransform:
        """``X_BT``: tool0 in the base frame at joint angles ``q`` (6,) [rad]."""
        self._set_state(_joint_vector("q", q), self._zeros)
        return self._tool_frame.CalcPose(self._context, self._base_frame)

    def forward_kinematics(self, q: object) -> np.ndarray:
        """``X_BT`` as a 4x4 homogeneous matrix [m]."""
        return self.pose(q).GetAsMatrix4()

    def jacobian(self, q: object) -> np.ndarray:
        """(6, 6) spatial velocity Jacobian of tool0 in base: rows (omega, v)."""
        self._set_state(_joint_vector("q", q), self._zeros)
        return self.plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, self._tool_frame, np.zeros(3),
            self._base_frame, self._base_frame,
        )

    def inverse_dynamics(self, q: object, qd: object, qdd: object) -> np.ndarray:
        """(6,) [N m] joint torques that produce ``qdd`` at state (``q``, ``qd``)."""
        self._set_state(_joint_vector("q", q), _joint_vector("qd", qd))
        # CalcInverseDynamics leaves out force elements; gravity's generalized force tau_g
        # acts on the arm, so the motors must supply -tau_g on top.
        return self.plant.CalcInverseDynamics(self._context, _joint_vector("qdd", qdd),
                                              self._no_forces) \
            - self.plant.CalcGravityGeneralizedForces(self._context)

    def gravity_torque(self, q: object) -> np.ndarray:
        """(6,) [N m] torques that hold the arm still at ``q``: ``inverse_dynamics(q, 0, 0)``."""
        return self.inverse_dynamics(q, self._zeros, self._zeros)

    def mass_matrix(self, q: object) -> np.ndarray:
        """(6, 6) [kg m^2] joint-space mass matrix M(q)."""
        self._set_state(_joint_vector("q", q), self._zeros)
        return self.plant.CalcMassMatrix(self._context)

    def bias_torque(self, q: object, qd: object) -> np.ndarray:
        """(6,) [N m] Coriolis and centripetal torques C(q, qd) qd (gravity excluded)."""
        self._set_state(_joint_vector("q", q), _joint_vector("qd", qd))
        return self.plant.CalcBiasTerm(self._context)

    def forward_dynamics(self, q: object, qd: object, tau: object) -> np.ndarray:
        """(6,) [rad/s^2] accelerations under joint torques ``tau`` (6,) [N m]."""
        q, qd, tau = _joint_vector("q", q), _joint_vector("qd", qd), _joint_vector("tau", tau)
        self._set_state(q, qd)
        # Drake's articulated-body forward dynamics, independent of the inverse dynamics.
        # Torques go in as applied generalized forces: the actuation port would clamp them
        # to the effort limits, and this is the model's dynamics, not the motors'.
        self.plant.get_actuation_input_port().FixValue(self._context, self._zeros)
        self.plant.get_applied_generalized_force_input_port().FixValue(self._context, tau)
        derivatives = self.plant.AllocateTimeDerivatives()
        self.plant.CalcTimeDerivatives(self._context, derivatives)
        return derivatives.get_vector().CopyToVector()[NUM_JOINTS:]

    def path_torque_coefficients(
        self, q: np.ndarray, dq_ds: np.ndarray, d2q_ds2: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Torque along a path as ``m * sdd + c * sd^2 + g`` at one path point.

        With q(s), the torque is M(q) q' sdd + (M(q) q'' + C(q, q') q') sd^2 + g(q).
        Returns (m, c, g), each (6,) [N m per unit].
        """
        m, c, g = self.path_torque_coefficients_batch(
            np.atleast_2d(_joint_vector("q", q)), np.atleast_2d(_joint_vector("dq_ds", dq_ds)),
            np.atleast_2d(_joint_vector("d2q_ds2", d2q_ds2)))
        return m[0], c[0], g[0]

    def path_dynamics_terms_batch(self, q: np.ndarray, dq_ds: np.ndarray,
                                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M(q) (K, 6, 6), the bias C(q, q') q' (K, 6) and -g-force (K, 6) at K path points.

        :meth:`path_torque_coefficients_batch` is m = M q', c = M q'' + bias, g from these;
        a caller that caches them per path point (q, q') applies any q'' afterwards.
        """
        plant, context = self.plant, self._context
        K = q.shape[0]
        # each M[k] column-major as Drake returns it, so products with it round as before
        M = np.empty((K, NUM_JOINTS, NUM_JOINTS)).transpose(0, 2, 1)
        bias = np.empty((K, NUM_JOINTS))
        g = np.empty((K, NUM_JOINTS))
        # one contiguous (q, q') row per point: Drake reads it without a copy per point
        states = np.ascontiguousarray(np.hstack([q, dq_ds]), dtype=float)
        set_state = plant.SetPositionsAndVelocities
        mass, bias_term = plant.CalcMassMatrix, plant.CalcBiasTerm
        gravity = plant.CalcGravityGeneralizedForces
        for k in range(K):
            set_state(context, states[k])
            M[k] = mass(context)
            bias[k] = bias_term(context)
            g[k] = gravity(context)
        np.negative(g, out=g)
        return M, bias, g

    def path_torque_coefficients_batch(
        self, q: np.ndarray, dq_ds: np.ndarray, d2q_ds2: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`path_torque_coefficients` at K path points at once.

        Inputs (K, 6) [rad], [rad/unit], [rad/unit^2], already validated by the caller (this
        is the planners' hot path); returns three (K, 6) arrays [N m per unit]. One Drake
        loop (:meth:`path_dynamics_terms_batch`), then m = M q' and c = M q'' + bias batched.
        """
        M, bias, g = self.path_dynamics_terms_batch(q, dq_ds)
        # batched matmul on column-major M[k]: bit for bit Drake's M @ v at each point
        m = np.matmul(M, dq_ds[:, :, None])[:, :, 0]
        c = np.matmul(M, d2q_ds2[:, :, None])[:, :, 0] + bias
        return m, c, g

    def inverse_dynamics_batch(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> np.ndarray:
        """(K, 6) [N m] inverse dynamics at K validated states (K, 6): the checks' hot path."""
        plant, context, forces = self.plant, self._context, self._no_forces
        tau = np.empty((q.shape[0], NUM_JOINTS))
        state = np.empty(2 * NUM_JOINTS)
        for k in range(q.shape[0]):
            state[:NUM_JOINTS] = q[k]
            state[NUM_JOINTS:] = qd[k]
            plant.SetPositionsAndVelocities(context, state)
            tau[k] = plant.CalcInverseDynamics(context, qdd[k], forces) \
                - plant.CalcGravityGeneralizedForces(context)
        return tau

    def inverse_kinematics(
        self,
        X_BT: object,
        q_seed: object,
        *,
        tolerance_m: float = 1e-10,
        max_iterations: int = 200,
    ) -> np.ndarray:
        """Joint angles (6,) [rad] putting tool0 at ``X_BT`` (4x4 or RigidTransform).

        Damped least squares on the spatial Jacobian, started at ``q_seed``; raises
        :class:`InverseKinematicsError` with the residual when it does not converge.
        """
        target = X_BT if isinstance(X_BT, RigidTransform) else RigidTransform(
            np.asarray(X_BT, dtype=float))
        q = _joint_vector("q_seed", q_seed).copy()
        damping = 1e-6
        pos_err = rot_err = np.inf
        for _ in range(max_iterations):
            current = self.pose(q)
            error = _pose_error(current, target)
            rot_err, pos_err = float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))
            if pos_err < tolerance_m and rot_err < tolerance_m:
                return q
            J = self.jacobian(q)
            step = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), error)
            scale = min(1.0, 0.5 / max(np.max(np.abs(step)), 1e-12))
            q = q + scale * step
        raise InverseKinematicsError(
            f"inverse kinematics did not converge in {max_iterations} iterations: "
            f"position error {pos_err:.3e} m, rotation error {rot_err:.3e} rad",
            position_error_m=pos_err, rotation_error_rad=rot_err, iterations=max_iterations,
        )


def _pose_error(current: RigidTransform, target: RigidTransform) -> np.ndarray:
    """(6,) spatial error (rotation vector, translation) from current to target, in base."""
    R_err = target.rotation().multiply(current.rotation().inverse())
    angle_axis = R_err.ToAngleAxis()
    w = angle_axis.axis() * angle_axis.angle()
    return np.concatenate([w, target.translation() - current.translation()])


def load_model(
    payload_kg: float = 0.0,
    payload_p_TP_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> UR5eModel:
    """A UR5e with an optional point-mass payload [kg] at ``payload_p_TP_m`` in tool0 [m]."""
    plant = MultibodyPlant(0.0)
    handles = build_ur5e(plant, payload_kg, payload_p_TP_m)
    plant.Finalize()
    return UR5eModel(plant, handles)


__all__ = [
    "MODEL_INSTANCE_NAME",
    "TOOL_FRAME_NAME",
    "ModelCache",
    "UR5eHandles",
    "UR5eModel",
    "add_ur5e",
    "build_ur5e",
    "dh_transform",
    "load_model",
]


class ModelCache:
    """UR5e models by payload, each built once (building a plant takes tens of ms)."""

    def __init__(self) -> None:
        self._models: dict[float, UR5eModel] = {}

    def get(self, payload_kg: float) -> UR5eModel:
        """The model with a point payload of ``payload_kg`` at the flange."""
        if payload_kg not in self._models:
            self._models[payload_kg] = load_model(payload_kg)
        return self._models[payload_kg]
