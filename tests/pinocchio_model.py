"""The arm on a free-flying base as a pinocchio model, built independently of hyperik's mass code: the
kinematics from hyperik's URDF (whose frames pinocchio's FK matches to 1e-15), every inertia from pinocchio's
own constructors (``Inertia.FromCylinder`` turned onto the link's x axis).  Test modules import it after
``pytest.importorskip("pinocchio")``."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hyperik.kinematics.chain import Chain
from hyperik.kinematics.urdf import UrdfArm, urdf_text


def free_flyer_model(chain: Chain, link_radius_m: float, base_mass_kg: float, base_inertia_kgm2, base_com_m,
                     link_mass_kg, payload_kg: float = 0.0, link_inertia_kgm2=None):
    """The pinocchio model (free-flyer root, then q1..qn) and its data.  Link j (1..M) is the body of joint
    q_2j, a cylinder from its origin to (L, 0, 0); the payload a point mass at the tool, (L, 0, 0) in the
    frame of q_n."""
    model = pin.buildModelFromXML(urdf_text(UrdfArm(chain, link_radius_m, 1.0)), pin.JointModelFreeFlyer())
    inertia = np.diag(base_inertia_kgm2) if np.ndim(base_inertia_kgm2) == 1 else np.array(base_inertia_kgm2)
    model.inertias[1] = pin.Inertia(float(base_mass_kg), np.array(base_com_m, dtype=float), inertia)
    L = chain.link_length_m
    masses = np.broadcast_to(np.asarray(link_mass_kg, dtype=float), (chain.n_ujoints,))
    onto_x = pin.SE3(pin.utils.rotate("y", np.pi / 2), np.array([L / 2, 0.0, 0.0]))
    for j, m in enumerate(masses):
        if link_inertia_kgm2 is None:
            body = pin.Inertia.FromCylinder(float(m), link_radius_m, L).se3Action(onto_x)
        else:
            own = np.diag(link_inertia_kgm2) if np.ndim(link_inertia_kgm2) == 1 else np.array(link_inertia_kgm2)
            body = pin.Inertia(float(m), np.array([L / 2, 0.0, 0.0]), own)
        model.inertias[2 * j + 3] = body  # joint ids: 1 the free flyer, 1 + i the joint q_i
    if payload_kg:
        last = model.njoints - 1
        model.inertias[last] = model.inertias[last] + pin.Inertia(float(payload_kg), np.array([L, 0.0, 0.0]),
                                                                  np.zeros((3, 3)))
    return model, model.createData()


def configuration(pose_wxyz: np.ndarray, q: np.ndarray) -> np.ndarray:
    """pinocchio's q: base position, quaternion x y z w, then the joints."""
    pose = np.asarray(pose_wxyz, dtype=float)
    return np.concatenate([pose[:3], pose[4:7], pose[3:4], q])


def zero_momentum_twist(model, data, q_pin: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The base twist (local linear, local angular) that zeroes the centroidal momentum for joint rates dq."""
    A = pin.computeCentroidalMap(model, data, q_pin)
    return -np.linalg.solve(A[:, :6], A[:, 6:] @ dq)
