"""closedloop.loop_transfer on a loop that control.interconnect refuses: sensors with
feedthrough from the forces and a controller with a direct term close an algebraic
loop, solved exactly here; checked against the frequency-domain formula
``L = -eᵀ K G (I - P K G)⁻¹ e``, built in the test."""

import control
import numpy as np
import pytest

from suspctl.closedloop import loop_transfer
from suspctl.errors import UnstableSystemError


def _plant_and_controller(dc_scale=1.0):
    rng = np.random.default_rng(7)
    A = np.array([[0.0, 1.0, 0.0], [-40.0, -2.0, 5.0], [0.0, 0.0, -3.0]])
    B = rng.normal(size=(3, 3))  # force_a, force_b, road
    C = rng.normal(size=(2, 3))
    D = np.hstack([0.3 * rng.normal(size=(2, 2)), np.zeros((2, 1))])  # acc sees the forces
    plant = control.ss(A, B, C, D, inputs=["force_a", "force_b", "road"],
                       outputs=["acc_1", "acc_2"], states=["x1", "x2", "x3"], name="car")
    Ac = np.array([[-5.0]])
    Bc = np.array([[1.0, -0.5]])
    Cc = np.array([[2.0], [-1.0]])
    Dc = dc_scale * np.array([[-0.8, 0.2], [0.4, -0.6]])
    ctrl = control.ss(Ac, Bc, Cc, Dc, inputs=["acc_1", "acc_2"],
                      outputs=["force_a", "force_b"], states=["c"], name="ctrl")
    return plant, ctrl


@pytest.mark.parametrize("actuator", ["force_a", "force_b"])
def test_the_loop_with_feedthrough_equals_the_formula(actuator):
    plant, ctrl = _plant_and_controller()
    L = loop_transfer(plant, ctrl, actuator)
    k = ["force_a", "force_b"].index(actuator)
    e = np.zeros((2, 1))
    e[k] = 1.0
    P = np.eye(2) - e @ e.T
    for w in (0.1, 1.0, 6.3, 40.0):
        s = 1j * w
        G = np.asarray(plant(s))[:, :2]
        K = np.asarray(ctrl(s))
        want = -(e.T @ K @ G @ np.linalg.solve(np.eye(2) - P @ K @ G, e))[0, 0]
        assert complex(np.asarray(L(s)).ravel()[0]) == pytest.approx(want, rel=1e-10)


def test_an_ill_posed_loop_is_named():
    plant, ctrl = _plant_and_controller()
    # make I - P Dc Dsu singular for the cut at force_a: the force_b row closes a loop of gain 1
    Dsu = np.asarray(plant.D)[:, :2]
    Dc = np.asarray(ctrl.D).copy()
    Dc[1] = np.linalg.lstsq(Dsu.T, np.array([0.0, 1.0]), rcond=None)[0]
    bad = control.ss(ctrl.A, ctrl.B, ctrl.C, Dc, inputs=ctrl.input_labels,
                     outputs=ctrl.output_labels, states=ctrl.state_labels)
    with pytest.raises(UnstableSystemError, match="algebraic loop"):
        loop_transfer(plant, bad, "force_a")
