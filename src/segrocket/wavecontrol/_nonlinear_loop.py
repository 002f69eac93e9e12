"""The WBC loop, designed on the linear model, closed around a nonlinear (or saturated) plant.

The controller is the one :func:`segrocket.simulate` designs from the linear model's
chain; the plant is integrated with :func:`scipy.integrate.solve_ivp`:

* plant ``x = [q, q']``: the ``rhs(t, x, u)`` of a nonlinear plant, either the Kane
  rocket of :func:`segrocket.derive_nonlinear` (:class:`~segrocket.NonlinearNumericRocket`)
  or any description's :meth:`segrocket.Multibody.nonlinear`
  (:class:`~segrocket.NonlinearMultibody`: slosh, trees, torques), with the coordinates
  and inputs of the design model, in its order (checked by name); or, for a linear
  plant with actuator limits, ``q'' = M^-1 (B u - K q)``;
* controller ``x_w' = A_w x_w + B_w [x1, f0, r]``, ``f_r = C_w x_w + D_w [x1, f0, r]``
  (Eqs. 37-40), with ``x1`` the measured sensor reading (exactly ``y_i = C_i q``: an
  attitude relative to rest, a slosh coordinate);
* actuator: the physical input is ``sign * f0`` (for a blend, ``sign * w_k * f0`` on each
  input k, and a saturation or rate limit of input k bounds the command ``f0`` by
  ``limit_k / |w_k|``: the tightest over the blend applies). Ideal: ``f0 = sat(f_r)``. With a lag
  ``tau``: ``tau f0' = sat(f_r) - f0``; with a rate limit ``R`` (needs a lag):
  ``f0' = clip((sat(f_r) - f0) / tau, -R, R)``;
* anti-windup: the controller is fed the *actual* (saturated, rate-limited) force ``f0``,
  as WBC prescribes (it measures the force the actuator applies, and its wave model is
  driven by it), so no controller state integrates a demand the actuator cannot meet.
* digital controller (``sample_rate``): the controller's zero-order-hold equivalent
  (:func:`._sampled.zoh`) reads ``[x1, f0, r]`` at every sample ``t_k = k T``; the command
  it computes is held from ``t_(k + 1)`` to ``t_(k + 2)`` (one sample of computation delay,
  limited as ``f_r`` is); the plant and actuator are integrated one sample interval at a
  time under the held command (one ``solve_ivp`` per interval, their dense outputs joined
  for the metrics). The step of ``r`` only.

The reported outputs are the design model's sensors ``y = C q`` and the chain positions
``x = P q``. Integration: DOP853 (explicit Runge-Kutta of order 8), ``rtol = 1e-9`` and
``atol = rtol s / 10`` on every state by default, ``s = |r|`` or, with a force limit, the
smaller step whose first command just reaches it (the outputs are of the order of ``s``: a
tenth of the relative tolerance at that scale, so states that stay near zero, the barely
excited high modes, do not set the step), dense output; the settling times and
overshoots are located on the dense output, step by step (:func:`._metrics.locate`, the
locator of the exact linear response), so to the integrator's accuracy and independent of
the output grid. The integration runs with one BLAS thread
(:func:`segrocket._threads.blas_threads`): its products are of order ``2 N + 4`` and there
are ~1e5 of them, where a second thread only waits for a core on a busy machine.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._errors import ShapeError, TuningError
from .._threads import THREADED_SIZE, blas_threads
from .._validation import FloatArray, check_type, lookup_name, positive_number
from ..core._chain import EquivalentChain
from ..model._engine import NonlinearMultibody
from ..model._nonlinear import NonlinearNumericRocket
from ..model._numeric import NumericRocket
from ._controller import WBCController
from ._forced import ForcedResponse, SimulatedSignals
from ._metrics import NODES, locate
from ._plant import chain_vectors, reported_positions
from ._step import StepResponse

__all__ = ["nonlinear_step_response", "nonlinear_forced_response", "Limits", "NonlinearPlant"]

#: The integrator: explicit Dormand-Prince 8(5,3). The loop is not stiff (its fastest
#: closed-loop modes are resolved anyway to locate the metrics), and DOP853 needs fewer
#: right-hand-side evaluations than LSODA for the accuracy the metrics need.
_METHOD = "DOP853"

#: Per input name: a bound on its magnitude (saturation) or on its rate.
Limits = Mapping[str, float]


def _limits(name: str, limits: Limits | None, model: NumericRocket, unit: str
            ) -> dict[str, float]:
    if limits is None:
        return {}
    if not isinstance(limits, Mapping):
        raise TuningError(f"{name} must map input names to limits, e.g. {{'delta': 0.1}}; "
                          f"got {limits!r}")
    out = {}
    for key, value in limits.items():
        lookup_name(key, model.inputs, "input")
        out[key] = positive_number(f"{name}[{key!r}]", value, error=TuningError, unit=unit)
    return out


class _LinearPlant:
    """The linear model as a plant with the nonlinear plant's ``rhs`` signature."""

    def __init__(self, model: NumericRocket) -> None:
        n = model.n_segments
        self.n_segments = n
        self._Minv_K = np.linalg.solve(model.M, model.K)
        self._Minv_B = np.linalg.solve(model.M, model.B)
        assert model.D is not None        # NumericRocket fills it (zeros without dashpots)
        self._Minv_D = np.linalg.solve(model.M, model.D)

    def rhs(self, t: float, x: FloatArray, r: FloatArray) -> FloatArray:
        n = self.n_segments
        return np.concatenate([x[n:], self._Minv_B @ r - self._Minv_K @ x[:n]
                               - self._Minv_D @ x[n:]])


#: The nonlinear plants the loop flies.
NonlinearPlant = NonlinearNumericRocket | NonlinearMultibody


def _check_plant(plant: object, model: NumericRocket) -> None:
    """``plant`` is a nonlinear plant with the design model's coordinates and inputs."""
    check_type("plant", plant, (NonlinearNumericRocket, NonlinearMultibody),
               " (see derive_nonlinear or Multibody.nonlinear)")
    assert isinstance(plant, (NonlinearNumericRocket, NonlinearMultibody))
    if plant.coordinates == model.coordinates and plant.inputs == model.inputs:
        return
    if isinstance(plant, NonlinearNumericRocket):
        raise ShapeError(f"plant has {plant.n_segments} segments (coordinates "
                         f"{list(plant.coordinates)}) and inputs {list(plant.inputs)}; the "
                         f"design model has {model.n_segments} (coordinates "
                         f"{list(model.coordinates)}) and inputs {list(model.inputs)}; a "
                         f"design flies on a model of another size by station through its "
                         f"description's nonlinear model (segmented_rocket(N, "
                         f"params).nonlinear())")
    raise ShapeError(f"plant has the coordinates {list(plant.coordinates)} and inputs "
                     f"{list(plant.inputs)}; the design model has the coordinates "
                     f"{list(model.coordinates)} and inputs {list(model.inputs)} (the plant "
                     f"must share them, in the same order)")


def nonlinear_step_response(model: NumericRocket, chain: EquivalentChain,
                            controller: WBCController, plant: NonlinearPlant | None, *,
                            r: float, saturation: Limits | None, rate_limit: Limits | None,
                            actuator_lag: float, t_end: float, n_samples: int = 2001,
                            rtol: float = 1e-9, servo: Any = None,
                            sample_rate: float | None = None) -> StepResponse:
    """Step response of the WBC loop around ``plant`` (the linear ``model`` if ``None``).

    See :func:`segrocket.simulate` (``plant=``, ``saturation=``, ``rate_limit=``,
    ``actuator=``, ``sample_rate=``) for the public interface and the module docstring for
    the model of the loop. ``servo``: a second-order :class:`~segrocket.Servo` (states
    ``f0, f0'``; the command clipped at the force limit, the velocity ``f0'`` held within
    the rate limit). ``sample_rate``: the digital controller (module notes).
    """
    resp = _integrate(model, chain, controller, plant, r=r, saturation=saturation,
                      rate_limit=rate_limit, actuator_lag=actuator_lag, t_end=t_end,
                      n_samples=n_samples, rtol=rtol, signals=None, servo=servo,
                      sample_rate=sample_rate)
    assert isinstance(resp, StepResponse)
    return resp


def nonlinear_forced_response(model: NumericRocket, chain: EquivalentChain,
                              controller: WBCController, plant: NonlinearPlant | None, *,
                              signals: SimulatedSignals, saturation: Limits | None,
                              rate_limit: Limits | None, actuator_lag: float, t_end: float,
                              n_samples: int = 2001, rtol: float = 1e-9,
                              servo: Any = None) -> ForcedResponse:
    """The loop of :func:`nonlinear_step_response` driven by ``signals`` from rest.

    The reference is ``signals.reference_at(t)``, the actuator command ``f_r +
    signals.command_at(t)`` (limited as ``f_r`` is), the plant's inputs gain
    ``signals.inputs_at(t)`` and its generalised forces ``signals.force_at(t)`` (a torque
    on a body: exact also for the nonlinear plant, whose attitudes are ``C q``).
    """
    resp = _integrate(model, chain, controller, plant, r=1.0, saturation=saturation,
                      rate_limit=rate_limit, actuator_lag=actuator_lag, t_end=t_end,
                      n_samples=n_samples, rtol=rtol, signals=signals, servo=servo)
    assert isinstance(resp, ForcedResponse)
    return resp


def _integrate(model: NumericRocket, chain: EquivalentChain, controller: WBCController,
               plant: NonlinearPlant | None, *, r: float, saturation: Limits | None,
               rate_limit: Limits | None, actuator_lag: float, t_end: float,
               n_samples: int, rtol: float, signals: SimulatedSignals | None,
               servo: Any = None, sample_rate: float | None = None
               ) -> StepResponse | ForcedResponse:
    """The integrated loop: a step of ``r``, or (``r = 1``) the ``signals``."""
    n = model.n_segments
    if plant is not None:
        _check_plant(plant, model)
    sat = _limits("saturation", saturation, model, "input units")
    rates = _limits("rate_limit", rate_limit, model, "input units per second")
    if rates and actuator_lag <= 0 and servo is None:
        raise TuningError("rate_limit needs an actuator with dynamics: give actuator_lag > 0 "
                          "(its time constant in s)")
    w, v, own = chain_vectors(model, chain)
    if not own:  # a design moved by station: a limit must name an input it moved to
        driven = [name for k, name in enumerate(model.inputs) if w[k]]
        for what, limits in (("saturation", sat), ("rate_limit", rates)):
            for key in limits:
                if key not in driven:
                    raise TuningError(f"{what} names the input {key!r}, which the design "
                                      f"does not drive on this plant: its inputs moved by "
                                      f"station to {', '.join(driven)}")
    sign = float(chain.sign)
    # the command's limits: every blended input k carries |w_k f0| (module notes)
    used = [(name, abs(float(w[k]))) for k, name in enumerate(model.inputs) if w[k]]
    limit = min((sat.get(name, np.inf) / a for name, a in used), default=np.inf)
    rate = min((rates.get(name, np.inf) / a for name, a in used), default=np.inf)
    lag = actuator_lag > 0 or servo is not None    # f0 is a state
    dynamics = plant if plant is not None else _LinearPlant(model)
    A_w, B_w, C_w, D_w = controller.A, controller.B, controller.C[0], controller.D[0]
    c_row = v @ model.C
    nx = 2 * n
    nz = nx + 4 + (2 if servo is not None else int(lag))
    # the controller as rows over the loop state z = [q, q', x_w(, f0)], x1 = c_row q:
    # f_r = C_w x_w + D_w[0] x1 + D_w[2] r and x_w' = A_w x_w + B_w [x1, f0, r]; written
    # for f0 = f_r (no limit acting), corrected by B_w[:, 1] (f0 - f_r) otherwise
    request = np.zeros(nz)
    request[:n] = D_w[0] * c_row
    request[nx:nx + 4] = C_w
    request_offset = float(D_w[2] * r)
    wave_force = np.array(B_w[:, 1])
    wave = np.zeros((4, nz))
    wave[:, :n] = np.outer(B_w[:, 0], c_row)
    wave[:, nx:nx + 4] = A_w
    # one product gives [f_r, q', 0, x_w'(, 0)] over z (the accelerations and the lag's rate
    # are written over their rows)
    linear = np.zeros((1 + nz, nz))
    linear[0] = request
    linear[1:1 + n, n:nx] = np.eye(n)
    linear[1 + nx:1 + nx + 4] = wave + np.outer(wave_force, request)
    offset = np.zeros(1 + nz)
    offset[0] = request_offset
    offset[1 + nx:1 + nx + 4] = B_w[:, 2] * r + wave_force * request_offset
    drive = sign * w
    # the nonlinear plant's accelerations without its argument checks
    accelerations = None if plant is None else plant._rates
    hooks = signals
    forced = hooks is not None and bool(hooks.forces)

    w2 = two_zeta_w = 0.0
    if servo is not None:
        w2, two_zeta_w = servo.bandwidth ** 2, 2.0 * servo.damping * servo.bandwidth

    def ideal_rhs(t: float, z: FloatArray) -> FloatArray:
        # no limit, lag, servo or signal: the applied force is the request, f0 = f_r
        v = linear @ z
        v += offset
        out = v[1:]
        if accelerations is None:
            out[:nx] = dynamics.rhs(t, z[:nx], drive * v[0])
        else:
            out[n:nx] = accelerations(z[:nx], drive * v[0])
        return out

    def rhs(t: float, z: FloatArray) -> FloatArray:
        v = linear @ z
        v += offset if hooks is None else offset * hooks.reference_at(t)
        f_r = float(v[0])
        out = v[1:]
        command = f_r if hooks is None else f_r + hooks.command_at(t)
        # the applied force never exceeds the limit (the lag state can, by the integrator's
        # tolerance, so it is clipped as well)
        f0 = min(max(float(z[nx + 4]) if lag else command, -limit), limit)
        if f0 != f_r:
            out[nx:nx + 4] += wave_force * (f0 - f_r)
        u = drive * f0 if hooks is None else drive * f0 + hooks.inputs_at(t)
        if accelerations is None:
            out[:nx] = dynamics.rhs(t, z[:nx], u)
        else:
            out[n:nx] = accelerations(z[:nx], u)
        if forced:
            assert hooks is not None
            mass = model.M if plant is None else plant.mass_matrix(z[:n])
            out[n:nx] += np.linalg.solve(mass, hooks.force_at(t))
        if servo is not None:   # f0'' = w^2 (f_r - f0) - 2 zeta w f0', f0' within the rate
            x, speed = float(z[nx + 4]), float(z[nx + 5])
            push = w2 * (min(max(command, -limit), limit) - x) - two_zeta_w * speed
            if (speed >= rate and push > 0) or (speed <= -rate and push < 0):
                push = 0.0
            speed = min(max(speed, -rate), rate)
            if (x >= limit and speed > 0) or (x <= -limit and speed < 0):
                speed = 0.0
            out[nx + 4], out[nx + 5] = speed, push
        elif lag:
            out[nx + 4] = min(max((min(max(command, -limit), limit) - f0) / actuator_lag,
                                  -rate), rate)
        return out

    from scipy.integrate import solve_ivp  # (loaded only here: 0.15 s at start-up otherwise)

    if sample_rate is not None:
        assert hooks is None
        return _sampled(model, chain, controller, plant, dynamics, accelerations, r=r,
                        limit=limit, rate=rate, actuator_lag=actuator_lag, servo=servo,
                        t_end=t_end, n_samples=n_samples, rtol=rtol, sample_rate=sample_rate)

    z0 = np.zeros(nz)
    # the states' scale: |r|, or below it the step whose first command just reaches the
    # force limit (a demand far beyond the limit moves the plant at the limit's pace)
    scale = abs(r)
    if hooks is not None:  # the linear loop's response to the signals sets the scale
        grid = np.linspace(0.0, t_end, n_samples)
        on_grid = hooks.on_grid(grid)
        linear_resp = hooks.loop.forced_response(
            grid, reference=on_grid.get("r"),
            disturbances={k: v for k, v in on_grid.items() if k != "r"} or None)
        scale = max((float(np.abs(y).max()) for y in linear_resp.y.values()), default=0.0)
        scale = scale if scale > 0 else 1.0
    if np.isfinite(limit) and D_w[2] != 0:
        scale = min(scale, limit / abs(float(D_w[2])))
    ideal = not lag and not np.isfinite(limit) and hooks is None
    # the kernels are small (order 2 N + 4) and called ~1e5 times: one BLAS thread
    with blas_threads(THREADED_SIZE):
        sol = solve_ivp(ideal_rhs if ideal else rhs, (0.0, t_end), z0, method=_METHOD,
                        rtol=rtol, atol=0.1 * rtol * scale, dense_output=True)
        if not sol.success:
            raise TuningError(f"the closed-loop simulation failed at t = {sol.t[-1]:.4g} s: "
                              f"{sol.message}")
        t = np.linspace(0.0, t_end, n_samples)
        Z = sol.sol(t).T
    # the sensors, then (on the chain's own model) the chain positions, as rocket_plant
    out_rows, names, sensor = reported_positions(model, chain, v, own)
    outputs = Z[:, :n] @ out_rows.T
    y = {name: outputs[:, k] for k, name in enumerate(names)}
    if hooks is not None:
        requested = Z @ request + request_offset * on_grid.get("r", np.zeros(t.size))
        commanded = requested + np.array([hooks.command_at(float(s)) for s in t])
        applied = np.clip(Z[:, nx + 4] if lag else commanded, -limit, limit)
        return ForcedResponse(
            t, y, on_grid, np.zeros(hooks.loop.n_states), chain.output
            if len(chain.output_weights) == 1 else "x1", hooks.loop,
            plant="nonlinear" if plant is not None else "linear, saturated",
            actuators={**_histories(model, chain, w, sign * applied, own), "f0": applied,
                       "f_r": requested})
    requested = Z @ request + request_offset
    applied = np.clip(Z[:, nx + 4] if lag else requested, -limit, limit)
    speeds = Z[:, n:nx]
    peak = np.abs(speeds).max()
    at_rest = bool(peak == 0 or np.abs(speeds[-1]).max() <= 1e-3 * peak)
    finite = bool(np.all(np.isfinite(Z)))
    with blas_threads(THREADED_SIZE):
        settling, overshoot = _metrics(sol, out_rows, n, r)
    final = {name: float(values[-1]) for name, values in y.items()}
    settle = {name: float(settling[k]) if at_rest else np.inf for k, name in enumerate(names)}
    over = {name: float(overshoot[k]) for k, name in enumerate(names)}
    return StepResponse(t, y, final, settle, over, at_rest, finite and at_rest, 0, False,
                        np.zeros(0, dtype=complex), sensor, float(r),
                        actuators={**_histories(model, chain, w, sign * applied, own),
                                   "f0": applied, "f_r": requested},
                        plant="nonlinear" if plant is not None else "linear, saturated")


def _sampled(model: NumericRocket, chain: EquivalentChain, controller: WBCController,
             plant: NonlinearPlant | None, dynamics: Any, accelerations: Any, *, r: float,
             limit: float, rate: float, actuator_lag: float, servo: Any, t_end: float,
             n_samples: int, rtol: float, sample_rate: float) -> StepResponse:
    """The loop with the digital controller (module notes): the plant and actuator
    integrated over one sample interval at a time under the held command, the
    controller's zero-order-hold equivalent updated at the samples."""
    from scipy.integrate import solve_ivp

    from ._sampled import zoh
    n = model.n_segments
    nx = 2 * n
    w, v, own = chain_vectors(model, chain)
    sign = float(chain.sign)
    drive = sign * w
    c_row = v @ model.C
    act = 2 if servo is not None else int(actuator_lag > 0)
    T = 1.0 / sample_rate
    Ad, Bd = zoh(np.asarray(controller.A, dtype=float), np.asarray(controller.B, dtype=float),
                 T)
    C_w, D_w = np.asarray(controller.C, dtype=float)[0], np.asarray(controller.D, dtype=float)[0]
    w2 = two_zeta_w = 0.0
    if servo is not None:
        w2, two_zeta_w = servo.bandwidth ** 2, 2.0 * servo.damping * servo.bandwidth

    def rhs(t: float, z: FloatArray, held: float) -> FloatArray:
        out = np.empty_like(z)
        command = min(max(held, -limit), limit)
        f0 = min(max(float(z[nx]), -limit), limit) if act else command
        if accelerations is None:
            out[:nx] = dynamics.rhs(t, z[:nx], drive * f0)
        else:
            out[:n] = z[n:nx]
            out[n:nx] = accelerations(z[:nx], drive * f0)
        if servo is not None:   # as the continuous loop's servo (module notes)
            x, speed = float(z[nx]), float(z[nx + 1])
            push = w2 * (command - x) - two_zeta_w * speed
            if (speed >= rate and push > 0) or (speed <= -rate and push < 0):
                push = 0.0
            speed = min(max(speed, -rate), rate)
            if (x >= limit and speed > 0) or (x <= -limit and speed < 0):
                speed = 0.0
            out[nx], out[nx + 1] = speed, push
        elif act:
            out[nx] = min(max((command - f0) / actuator_lag, -rate), rate)
        return out

    periods = max(1, int(np.ceil(t_end / T * (1.0 - 1e-12))))
    edges = np.minimum(np.arange(periods + 1) * T, t_end)
    edges[-1] = t_end
    z = np.zeros(nx + act)
    x_w = np.zeros(4)
    held = 0.0
    scale = abs(r)
    if np.isfinite(limit) and D_w[2] != 0:
        scale = min(scale, limit / abs(float(D_w[2])))
    knots: list[FloatArray] = []
    pieces: list[Any] = []
    holds = np.empty(periods)
    sols = []
    with blas_threads(THREADED_SIZE):
        for k in range(periods):
            # the readings at t_k: the sensor, the applied force, the reference
            f0 = (min(max(float(z[nx]), -limit), limit) if act
                  else min(max(held, -limit), limit))
            u = np.array([float(c_row @ z[:n]), f0, r])
            command = float(C_w @ x_w + D_w @ u)
            x_w = Ad @ x_w + Bd @ u
            holds[k] = held
            sol = solve_ivp(rhs, (edges[k], edges[k + 1]), z, method=_METHOD, rtol=rtol,
                            atol=0.1 * rtol * scale, dense_output=True, args=(held,))
            if not sol.success:
                raise TuningError(f"the closed-loop simulation failed at t = "
                                  f"{sol.t[-1]:.4g} s: {sol.message}")
            knots.append(sol.t if k == 0 else sol.t[1:])
            pieces.extend(sol.sol.interpolants)
            sols.append(sol.sol)
            z = sol.y[:, -1]
            held = command           # applied from the next sample on
        t = np.linspace(0.0, t_end, n_samples)
        which = np.minimum(np.searchsorted(edges, t, side="right") - 1, periods - 1)
        Z = np.empty((t.size, nx + act))
        for k in np.unique(which):
            sel = which == k
            Z[sel] = sols[k](t[sel]).T
    out_rows, names, sensor = reported_positions(model, chain, v, own)
    outputs = Z[:, :n] @ out_rows.T
    y = {name: outputs[:, j] for j, name in enumerate(names)}
    requested = holds[which]
    applied = np.clip(Z[:, nx] if act else requested, -limit, limit)
    speeds = Z[:, n:nx]
    peak = np.abs(speeds).max()
    at_rest = bool(peak == 0 or np.abs(speeds[-1]).max() <= 1e-3 * peak)
    finite = bool(np.all(np.isfinite(Z)))

    class _Joined:          # the intervals' dense outputs as one (for :func:`_metrics`)
        def __init__(self) -> None:
            self.t = np.concatenate(knots)
            self.sol = self
            self.interpolants = pieces

    with blas_threads(THREADED_SIZE):
        settling, overshoot = _metrics(_Joined(), out_rows, n, r)
    final = {name: float(values[-1]) for name, values in y.items()}
    settle = {name: float(settling[j]) if at_rest else np.inf for j, name in enumerate(names)}
    over = {name: float(overshoot[j]) for j, name in enumerate(names)}
    return StepResponse(t, y, final, settle, over, at_rest, finite and at_rest, 0, False,
                        np.zeros(0, dtype=complex), sensor, float(r),
                        actuators={**_histories(model, chain, w, sign * applied, own),
                                   "f0": applied, "f_r": requested},
                        plant="nonlinear" if plant is not None else "linear, saturated")


def _histories(model: NumericRocket, chain: EquivalentChain, w: FloatArray,
               command: FloatArray, own: bool) -> dict[str, FloatArray]:
    """The physical input histories: ``"-f2"`` (the signed name) for a single input of the
    chain's own model, else each driven input's name (a blend, or the inputs a design
    moved to on another model)."""
    if len(chain.input_weights) == 1 and own:
        return {chain.signed_input: command}
    return {name: w[k] * command for k, name in enumerate(model.inputs) if w[k]}


def _metrics(sol: Any, out_rows: FloatArray, n: int, r: float) -> tuple[FloatArray, FloatArray]:
    """Settling times and overshoots relative to ``r`` of the outputs ``out_rows @ q``,
    located on the integrator's dense output: the knots are its steps, each step's
    interpolant (a polynomial of degree 7 for DOP853) is evaluated at the locator's
    nodes, and every step is searched (:func:`._metrics.locate`, not ``sampled``)."""
    knots = np.asarray(sol.t)
    frac = (np.linspace(-1.0, 1.0, NODES) + 1.0) / 2.0
    nodes = np.empty((out_rows.shape[0], knots.size - 1, NODES))
    for k, piece in enumerate(sol.sol.interpolants):
        q = piece(knots[k] + (knots[k + 1] - knots[k]) * frac)[:n]
        nodes[:, k] = out_rows @ q
    at_knots = np.concatenate([nodes[:, :, 0], nodes[:, -1:, -1]], axis=1)
    finals = np.full(out_rows.shape[0], float(r))
    return locate(knots, at_knots, finals, lambda ks, rows: nodes[rows, ks])
