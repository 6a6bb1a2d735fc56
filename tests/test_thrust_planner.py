"""The thrust MPC (planning/thrust_mpc.py) and the controller's thrust (control/thrust.py)."""

from __future__ import annotations

import numpy as np
import pytest

from aquawalk.control.controller import ControllerConfig, WalkingController
from aquawalk.control.thrust import make_thrust_control
from aquawalk.experiments.energy import energy_summary
from aquawalk.experiments.speed import speed_gait, stepping_speed_mps, walk_options
from aquawalk.params import Params
from aquawalk.planning.gait import Gait
from aquawalk.planning.mpc import MpcPlanner

ON = Params().with_overrides(thrust={"enabled": True})


def _ramp(planner_window: int, t: float, speed: float, start: float = 0.5, dt: float = 0.05) -> np.ndarray:
    return np.maximum(0.0, speed * (t + dt * np.arange(planner_window) - start))


def _run(planner: object, speed: float, n: int = 60) -> list[tuple[np.ndarray, float, np.ndarray]]:
    s = np.zeros(3)
    planner.reset(s)  # type: ignore[attr-defined]
    out = []
    for k in range(n):
        win = _ramp(planner.window_length, k * 0.05, speed)  # type: ignore[attr-defined]
        j = planner.update(s, win)  # type: ignore[attr-defined]
        thrust = getattr(planner, "thrust_xz", np.zeros(2)).copy()
        out.append((s.copy(), j, thrust))
        planner.propagate(s, j, s)  # type: ignore[attr-defined]
    return out


def test_slow_plan_is_the_mpc_with_no_thrust() -> None:
    """Below the slip limit the thrust MPC plans the MPC's centre of mass and no thrust."""
    planner, _ = make_thrust_control(ON, "mpc", "full", ON.mpc.dt)
    mpc = MpcPlanner(planner.model, ON.mpc)
    for (s1, j1, t1), (s2, j2, _) in zip(_run(planner, 0.1), _run(mpc, 0.1), strict=True):
        assert j1 == pytest.approx(j2, abs=1e-6 * max(1.0, abs(j2)))
        assert np.abs(t1).max() < 1e-6
        np.testing.assert_allclose(s1, s2, atol=1e-8)


def test_fast_plan_thrusts_within_limits_where_the_feet_would_slide() -> None:
    planner, _ = make_thrust_control(ON, "mpc", "full", ON.mpc.dt)
    uip = planner.body.uip
    km = ON.thrust.friction_margin * uip.friction
    rate = ON.thrust.max_rate_n_per_s * ON.mpc.dt
    run = _run(planner, 0.5, 80)
    prev = np.zeros(2)
    used = False
    for s, _, t in run:
        assert planner.thrust_x_range_n[0] - 1e-6 <= t[0] <= planner.thrust_x_range_n[1] + 1e-6
        assert planner.thrust_z_range_n[0] - 1e-6 <= t[1] <= planner.thrust_z_range_n[1] + 1e-6
        assert np.all(np.abs(t - prev) <= rate + 1e-6)
        prev = t
        v = float(s[1])
        drag = uip.linear_damping * v + uip.quadratic_damping * abs(v) * v
        cap = km * (uip.net_weight_n - t[1])
        if drag > km * uip.net_weight_n + 1.0:
            used = True
            assert drag - t[0] <= cap * 1.05  # the plan's own slip limit holds (to its linearization)
    assert used and run[-1][0][1] > 0.45  # it planned the 0.5 m/s walk and thrust for it


def test_controller_thrust_only_when_on() -> None:
    gait = Gait.from_params(Params().gait)
    assert WalkingController(Params(), gait).thrust is None
    ctrl = WalkingController(ON, gait)
    assert ctrl.thrust is not None and ctrl.planner.method == "mpc-thrust"
    with pytest.raises(ValueError, match=r"thrust\.enabled"):
        WalkingController(ON, gait, ControllerConfig(method="preview"))


def test_speed_gait() -> None:
    for v in (0.1, 0.5, 0.9):
        p = speed_gait(Params(), v)
        assert stepping_speed_mps(p) == pytest.approx(v)
        assert p.gait.step_length <= 0.4 + 1e-12
    assert walk_options(Params(), None, "on").thrust.enabled
    with pytest.raises(ValueError, match="--speed"):
        speed_gait(Params(), -0.1)


class _Log:
    data = np.zeros((2, 1))

    def __getitem__(self, name: str) -> np.ndarray:
        return np.array([0.0, 2.0])  # x: 2 m walked


class _Run:
    energy = np.array([[3.0, -4.0, 10.0, 2.0]] * 250)  # 1 s of rows at 4 ms
    log = _Log()


def test_energy_summary_integrates_power() -> None:
    from aquawalk.robot import net_weight_n

    e = energy_summary(_Run(), Params())  # type: ignore[arg-type]
    assert e["thrust_energy_j"] == pytest.approx(10.0)
    assert e["hydraulic_work_j"] == pytest.approx(2.0)
    assert e["max_thrust_n"] == pytest.approx(5.0)
    assert e["cost_of_transport"] == pytest.approx(12.0 / (net_weight_n(Params()) * 2.0))


def test_walk_thrust_options_refuse_bad_input(tmp_path: object, capsys: pytest.CaptureFixture[str]) -> None:
    from aquawalk.cli.main import main

    out = str(tmp_path)
    assert main(["walk", "--speed", "5", "--duration", "1", "--out", out]) == 2
    assert "--speed = 5.0: must be in (0, 2] m/s" in capsys.readouterr().err
    assert main(["walk", "--thrust", "on", "--method", "preview", "--duration", "1", "--out", out]) == 2
    assert "thrust.enabled = True: needs the method 'mpc' or 'mpc-constrained'" in capsys.readouterr().err
