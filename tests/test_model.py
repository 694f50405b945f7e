"""Physics tests of the 4-DOF model and the RK4 plant (spec sections 1-2, [A26])."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sailnmpc.core.state import CONTROL_STATE, N_SIM_STATE, S
from sailnmpc.core.types import WindSample
from sailnmpc.model.dynamics import (
    CasadiMath,
    FloatMath,
    NumpyMath,
    casadi_rhs,
    control_rhs,
    forces,
    kinematics,
    rhs,
)
from sailnmpc.model.params import BoatParams, Limits, PlantConfig, seagull
from sailnmpc.model.plant import Plant, build_sample_map

CALM = WindSample(0.0, 0.0)


@pytest.fixture(scope="module")
def bp() -> BoatParams:
    return seagull()


@pytest.fixture(scope="module")
def f_casadi(bp: BoatParams) -> ca.Function:
    """The compiled 10-state CasADi rhs (module scope, so hypothesis may use it)."""
    return casadi_rhs(bp)


@pytest.fixture(scope="module")
def plant(bp: BoatParams) -> Plant:
    return Plant(bp, Limits(), PlantConfig())


def _energy(bp: BoatParams, x: np.ndarray) -> float:
    """Kinetic energy with added mass plus the roll restoring potential (J): the Fossen
    Coriolis/Munk terms do no work, so in calm air this can only decrease (spec 2.6)."""
    m = (
        bp.mass_kg - bp.added_mass_x_kg,
        bp.mass_kg - bp.added_mass_y_kg,
        bp.inertia_xx_kgm2 - bp.added_inertia_roll_kgm2,
        bp.inertia_zz_kgm2 - bp.added_inertia_yaw_kgm2,
    )
    kin = 0.5 * sum(mi * x[i] ** 2 for i, mi in enumerate(m))
    return kin + 0.5 * bp.mass_kg * bp.gravity_mps2 * bp.gm_t_m * math.sin(x[S.PHI]) ** 2


def _run(plant: Plant, x0: np.ndarray, rates: np.ndarray, wind: WindSample, n: int) -> np.ndarray:
    xs = [np.asarray(x0, dtype=float)]
    for k in range(n):
        xs.append(plant.step(xs[-1], rates[k] if rates.ndim == 2 else rates, wind))
    return np.array(xs)


def test_calm_pure_surge_decelerates_monotonically(plant: Plant) -> None:
    x0 = np.zeros(N_SIM_STATE)
    x0[S.U], x0[S.PSI] = 2.0, 0.5
    xs = _run(plant, x0, np.zeros(2), CALM, 600)
    u = xs[:, S.U]
    assert np.all(np.diff(u) < 0.0)
    assert np.all(u > 0.0) and u[-1] < 0.25
    # straight line: no sway, roll or yaw is created
    assert np.max(np.abs(xs[:, [S.V, S.P, S.R, S.PHI]])) < 1e-12
    assert np.allclose(xs[:, S.PSI], 0.5)


def test_calm_coasting_decays_and_roll_returns_to_zero(bp: BoatParams, plant: Plant) -> None:
    x0 = np.array([2.0, 0.3, 0.2, 0.1, 0.3, 0.5, 0.0, 0.0, -0.4, 0.2])
    xs = _run(plant, x0, np.zeros(2), CALM, 600)  # 60 s
    assert np.all(np.diff(xs[:, S.U]) < 0.0)
    energy = np.array([_energy(bp, x) for x in xs])
    assert np.all(np.diff(energy) < 0.0)
    assert energy[-1] < 0.01 * energy[0]
    assert np.max(np.abs(xs[-50:, S.PHI])) < math.radians(0.6)
    assert np.max(np.abs(xs[-50:, S.PHI])) < 0.1 * np.max(np.abs(xs[:50, S.PHI]))
    assert np.max(np.abs(xs[-50:, [S.V, S.P, S.R]])) < 0.05


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.0, math.pi])
@pytest.mark.parametrize("wind_from", [0.0, 1.0, -2.5])
def test_at_rest_apparent_wind_is_true_wind(bp: BoatParams, psi: float, wind_from: float) -> None:
    """At rest the only force is the sail's normal force 1/2 rho A K V^2 sin(alpha - delta_s)
    with the apparent-wind angle alpha = psi_tw - psi (spec 2.2-2.3)."""
    vw = 9.0
    q = 0.5 * bp.rho_air_kgpm3 * bp.sail_area_m2 * bp.sail_coeff
    alpha = wind_from - psi
    for ds in np.linspace(-math.pi / 2, math.pi / 2, 13):
        f = forces(NumpyMath, (0.0, 0.0, 0.0, 0.0), 0.0, psi, ds, 0.1, vw, wind_from, bp)
        v_aw = math.sqrt(vw**2 + bp.smoothing_mps**2)
        fn = q * v_aw * vw * math.sin(alpha - ds)
        assert f.surge == pytest.approx(fn * math.sin(ds), abs=1e-9)
        assert f.sway == pytest.approx(-fn * math.cos(ds), abs=1e-9)
        assert f.roll == pytest.approx(-bp.sail_z_m * f.sway, abs=1e-9)
        assert f.yaw == pytest.approx(bp.mast_x_m * f.sway, abs=1e-9)
    # sail feathered in the true wind: no force at all
    feather = math.remainder(alpha, math.pi)
    f = forces(NumpyMath, (0.0, 0.0, 0.0, 0.0), 0.0, psi, feather, 0.0, vw, wind_from, bp)
    assert max(abs(f.surge), abs(f.sway), abs(f.roll), abs(f.yaw)) < 1e-9


def test_head_wind_centred_sail_has_no_force(bp: BoatParams) -> None:
    f = forces(NumpyMath, (0.0, 0.0, 0.0, 0.0), 0.0, 0.3, 0.0, 0.0, 12.0, 0.3, bp)
    assert max(abs(f.surge), abs(f.sway), abs(f.roll), abs(f.yaw)) < 1e-12


def test_mirror_symmetry_of_tracks(plant: Plant) -> None:
    """Wind from +a vs -a with mirrored actuation and initial state: mirrored about the x axis."""
    rng = np.random.default_rng(3)
    n = 600  # 60 s
    rates = np.clip(rng.normal(0.0, 0.15, size=(n, 2)), -0.3, 0.3)
    rates[300:] = 0.0
    x0 = np.array([1.0, 0.1, 0.05, 0.02, 0.1, 0.9, 3.0, 2.0, -0.5, 0.1])
    flip = np.array([1, -1, -1, -1, -1, -1, 1, -1, -1, -1], dtype=float)
    a = _run(plant, x0, rates, WindSample(11.0, 0.4), n)
    b = _run(plant, flip * x0, -rates, WindSample(11.0, -0.4), n)
    np.testing.assert_allclose(b, a * flip, rtol=0.0, atol=1e-9)
    assert np.ptp(a[:, S.Y]) > 10.0  # the boat actually moved


_STATE = st.tuples(
    st.floats(-4.0, 4.0),
    st.floats(-2.0, 2.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-0.6, 0.6),
    st.floats(-4.0 * math.pi, 4.0 * math.pi),
    st.floats(-1e3, 1e3),
    st.floats(-1e3, 1e3),
    st.floats(-math.pi / 2, math.pi / 2),
    st.floats(-math.pi / 6, math.pi / 6),
)


@settings(max_examples=300, deadline=None)
@given(
    x=_STATE,
    w=st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2)),
    vw=st.floats(0.0, 20.0),
    wf=st.floats(-2.0 * math.pi, 2.0 * math.pi),
)
def test_numpy_and_casadi_agree(
    bp: BoatParams,
    f_casadi: ca.Function,
    x: tuple[float, ...],
    w: tuple[float, float],
    vw: float,
    wf: float,
) -> None:
    f_np = rhs(NumpyMath, list(x), list(w), vw, wf, bp)
    f_ca = np.asarray(f_casadi(x, w, vw, wf)).ravel()
    assert f_np.shape == (N_SIM_STATE,)
    assert np.all(np.isfinite(f_np)) and np.all(np.isfinite(f_ca))
    assert np.all(np.abs(f_np - f_ca) <= 1e-10 * np.maximum(1.0, np.abs(f_np)))
    xc = [x[i] for i in CONTROL_STATE]
    fc = control_rhs(NumpyMath, xc, list(w), vw, wf, bp)
    np.testing.assert_allclose(fc, f_np[list(CONTROL_STATE)], rtol=0.0, atol=1e-12)


def test_control_state_is_the_simulation_state_without_position() -> None:
    assert list(CONTROL_STATE) == [s for s in S if s not in (S.X, S.Y)]
    assert N_SIM_STATE == 10 and len(CONTROL_STATE) == 8


@given(st.floats(-3.0, 3.0), st.floats(-1.0, 1.0), st.floats(-0.5, 0.5), st.floats(-7.0, 7.0))
@settings(max_examples=50, deadline=None)
def test_kinematics_on_floats_equal_the_model_rows(u, v, phi, psi) -> None:
    """The guidance's float kinematics (paper Eq. 2) are the model's rows (math vs NumPy
    trigonometry: equal to rounding)."""
    bp = seagull()
    x = np.zeros(N_SIM_STATE)
    x[S.U], x[S.V], x[S.P], x[S.R], x[S.PHI], x[S.PSI] = u, v, 0.01, -0.02, phi, psi
    f = rhs(NumpyMath, x, [0.0, 0.0], 10.0, 0.3, bp)
    got = kinematics(FloatMath, (u, v, 0.01, -0.02), phi, psi)
    expected = [f[S.PHI], f[S.PSI], f[S.X], f[S.Y]]
    np.testing.assert_allclose(np.array(got, dtype=float), expected, rtol=1e-14, atol=1e-15)


def test_casadi_symbolic_rhs_matches_function(bp: BoatParams) -> None:
    """The same expression through CasadiMath directly (SX) equals the compiled Function."""
    x = ca.SX.sym("x", N_SIM_STATE)
    expr = rhs(CasadiMath, [x[i] for i in range(N_SIM_STATE)], [0.01, -0.02], 10.0, 0.3, bp)
    fun = ca.Function("g", [x], [expr])
    x0 = [1.2, 0.1, 0.02, -0.03, 0.1, 2.0, 0.0, 0.0, -0.7, 0.05]
    np.testing.assert_allclose(
        np.asarray(fun(x0)).ravel(),
        np.asarray(casadi_rhs(bp)(x0, [0.01, -0.02], 10.0, 0.3)).ravel(),
        atol=1e-12,
    )


def test_rk4_fourth_order(bp: BoatParams) -> None:
    """One 0.4-s sample with 1, 2, 4, 8 RK4 sub-steps against 256: error ratio ~16 per halving."""
    x0 = np.array([1.5, 0.2, 0.1, 0.05, 0.1, 1.2, 0.0, 0.0, -0.6, 0.1])
    w = np.array([0.1, -0.1])

    def run(n: int) -> np.ndarray:
        return np.asarray(
            build_sample_map(bp, 0.4, n)(x0, w, 12.0, 0.0, [0.0, 0.0], [0.0, 0.0, 0.0])
        ).ravel()

    ref = run(256)
    errs = [float(np.max(np.abs(run(n) - ref))) for n in (1, 2, 4, 8)]
    ratios = [errs[i] / errs[i + 1] for i in range(3)]
    assert all(10.0 < r < 24.0 for r in ratios), ratios

    # explicit Euler is only first order (ratio ~2)
    def euler(n: int) -> np.ndarray:
        return np.asarray(
            build_sample_map(bp, 0.4, n, "euler")(x0, w, 12.0, 0.0, [0.0, 0.0], [0.0, 0.0, 0.0])
        ).ravel()

    eul = [float(np.max(np.abs(euler(n) - ref))) for n in (4, 8)]
    assert 1.5 < eul[0] / eul[1] < 2.5


def test_plant_enforces_actuator_limits(plant: Plant) -> None:
    lim = plant.limits
    dt = plant.config.sample_time_s
    x = np.zeros(N_SIM_STATE)
    x[S.U], x[S.PSI] = 1.0, 1.5
    nxt = plant.step(x, np.array([100.0, -100.0]), WindSample(12.0, 0.0))
    assert nxt[S.DS] == pytest.approx(lim.sail_rate_max_radps * dt, abs=1e-12)
    assert nxt[S.DR] == pytest.approx(-lim.rudder_rate_max_radps * dt, abs=1e-12)
    # near the angle limit, the rate is reduced so the angle lands on the limit
    x[S.DS], x[S.DR] = lim.sail_max_rad - 0.005, -lim.rudder_max_rad + 0.001
    w = plant.limit_rates(x, np.array([1.0, -1.0]))
    assert w[0] == pytest.approx(0.005 / dt) and w[1] == pytest.approx(-0.001 / dt)
    # random huge commands for 30 s: angles never leave their ranges, steps never exceed rate
    rng = np.random.default_rng(7)
    xs = _run(plant, x, rng.choice([-50.0, 50.0], size=(300, 2)), WindSample(12.0, 0.0), 300)
    assert np.all(np.abs(xs[:, S.DS]) <= lim.sail_max_rad + 1e-12)
    assert np.all(np.abs(xs[:, S.DR]) <= lim.rudder_max_rad + 1e-12)
    assert np.all(np.abs(np.diff(xs[:, S.DS])) <= lim.sail_rate_max_radps * dt + 1e-12)
    assert np.all(np.abs(np.diff(xs[:, S.DR])) <= lim.rudder_rate_max_radps * dt + 1e-12)
    assert np.max(xs[:, S.DS]) == pytest.approx(lim.sail_max_rad)


def test_plant_is_deterministic_and_pure(bp: BoatParams, plant: Plant) -> None:
    other = Plant(bp, Limits(), PlantConfig())
    x0 = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    copy = x0.copy()
    rates = np.tile([0.05, 0.08], (200, 1))
    a = _run(plant, x0, rates, WindSample(12.0, 0.0), 200)
    b = _run(other, x0, rates, WindSample(12.0, 0.0), 200)
    c = _run(plant, x0, rates, WindSample(12.0, 0.0), 200)
    assert np.array_equal(a, b) and np.array_equal(a, c)
    assert np.array_equal(x0, copy)
