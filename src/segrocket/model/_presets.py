"""Descriptions of common vehicles built on :class:`~segrocket.Multibody`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._errors import ParameterError, SegmentCountError
from .._validation import check_work, integer, positive_number
from ._multibody import Multibody
from ._parameters import DAMPING_RATIO, DASHPOT, POSITION, check_segments, resolve_any

__all__ = ["segmented_rocket", "rocket_with_slosh", "hub_with_appendages",
           "rocket_description"]


def _per(value: Any, count: int) -> list[float]:
    return [float(v) for v in value] if isinstance(value, tuple) else [float(value)] * count


def _rocket_spec(n: int, resolved: Mapping[str, Any]) -> dict[str, Any]:
    m, inertia, h = (_per(resolved[x], n) for x in ("m", "I", "h"))
    k = _per(resolved["k"], n - 1) if n > 1 else []
    c = _per(resolved.get(DASHPOT, 0.0), n - 1) if n > 1 else []
    s = _per(resolved.get(POSITION, 1.0), n)
    bodies: list[dict[str, Any]] = [{"name": "segment1", "mass": m[0], "inertia": inertia[0],
                                     "length": h[0]}]
    for i in range(1, n):
        bodies.append({"name": f"segment{i + 1}", "mass": m[i], "inertia": inertia[i],
                       "length": h[i], "parent": f"segment{i}",
                       "joint": {"at_parent": [h[i - 1] / 2, 0.0], "at_child": [-h[i] / 2, 0.0],
                                 "stiffness": k[i - 1], "damping": c[i - 1],
                                 "name": f"phi{i}"}})
    return {
        "bodies": bodies,
        "thrust": {"body": "segment1", "at": [-h[0] / 2, 0.0], "force": float(resolved["T"]),
                   "gimbal": True, "name": "delta"},
        # the paper's f_i pushes along its x axis, to the right of the upright body: -y here
        "thrusters": [{"name": f"f{i + 1}", "body": f"segment{i + 1}",
                       "at": [(s[i] - 0.5) * h[i], 0.0], "direction": [0.0, -1.0]}
                      for i in range(n)],
        "sensors": [{"name": f"alpha{i + 1}", "body": f"segment{i + 1}"} for i in range(n)],
        "root_coordinate": "theta", "name": f"{n}-segment rocket"}


def segmented_rocket(n_segments: int, params: Mapping[str, Any] | None = None) -> Multibody:
    """The paper's planar rocket of N rigid segments as a :class:`~segrocket.Multibody`.

    Segment i (bottom first) is the body ``segment<i>`` of height ``h_i`` with
    its mass centre half-way up, joined to the segment below at their common
    end by the spring ``k_(i-1)`` and the dashpot ``c_(i-1)`` (coordinate
    ``phi<i-1>``); the gimballed
    thrust ``T`` at the base of segment 1 (input ``delta``); the thrusters
    ``f<i>`` at ``s_i h_i`` above the base of segment i, pushing to the right
    of the upright rocket; the sensors ``alpha<i>``, the segments' attitudes.
    Its numeric model is :func:`segrocket.rocket_matrices`'s.

    Parameters
    ----------
    n_segments : int
        N >= 1.
    params : mapping, optional
        As for :func:`segrocket.rocket_matrices` (``m, I, h, k, T, s`` and the
        joint dashpots ``c``; Table 1 and no dashpots by default). The modal
        damping ratios ``zeta`` are not a property of a description (no
        element of the multibody carries them): they are refused here.

    Returns
    -------
    Multibody

    Raises
    ------
    SegmentCountError, ParameterError
        As for :func:`segrocket.rocket_matrices`; ``zeta`` given.

    See Also
    --------
    segrocket.rocket_matrices, segrocket.rocket_with_slosh, segrocket.Multibody

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import rocket_matrices, segmented_rocket
    >>> rocket = segmented_rocket(3)
    >>> [b.name for b in rocket.bodies], rocket.thrust.force
    (['segment1', 'segment2', 'segment3'], 2300000.0)
    >>> bool(np.allclose(rocket.numeric().K, rocket_matrices(3).K, rtol=1e-13, atol=0))
    True

    Joint dashpots of 1e5 N m s/rad: the damping matrix acts on the joint angles.

    >>> segmented_rocket(3, {"c": 1e5}).numeric().D.diagonal().tolist()
    [0.0, 100000.0, 100000.0]
    """
    n = _segments(n_segments, "segmented_rocket")
    _refuse_modal(params, "segmented_rocket")
    return rocket_description(n, resolve_any(params, n))


def rocket_description(n_segments: int, resolved: Mapping[str, Any]) -> Multibody:
    """:func:`segmented_rocket` of resolved parameters (:func:`resolve_any`); ``zeta``, a
    property of the linear model only, is left out (for the models that carry it)."""
    return Multibody.from_dict(_rocket_spec(n_segments, resolved))


def _refuse_modal(params: Mapping[str, Any] | None, what: str) -> None:
    if params is not None and isinstance(params, Mapping) and DAMPING_RATIO in params:
        raise ParameterError(
            f"parameter {DAMPING_RATIO!r} (modal damping ratios) is given to {what}, but a "
            f"multibody description has no modal damping (its joints take the dashpots "
            f"{DASHPOT!r}); use segrocket.rocket_matrices(N, params) or "
            f"segrocket.derive(N).numeric(params) for a modally damped linear model")


_TANK_FIELDS = {"segment", "name", "damping", "mass", "at", "length", "stiffness", "radius",
                "fill_height", "density", "bottom", "modes", "kind"}


#: The memory a description takes per body [bytes] (measured: a peak of 3.0 kB per
#: segment building ``segmented_rocket(20000)``).
_BODY_BYTES = 3072


def _segments(n_segments: object, what: str) -> int:
    """``n_segments`` checked, and the description's size bounded before it is built."""
    n = check_segments(n_segments)
    check_work(f"{what}(N = {n})", _BODY_BYTES * float(n), error=SegmentCountError)
    return n


def rocket_with_slosh(n_segments: int, params: Mapping[str, Any] | None = None, *,
                      tanks: Sequence[Mapping[str, Any]] = ()) -> Multibody:
    """The segmented rocket with propellant slosh masses on chosen segments.

    Each tank is a mapping with ``"segment"`` (1-based) and either

    * its geometry, sized by :func:`segrocket.slosh_parameters` at the axial
      acceleration ``T / sum(m)`` of the vehicle: ``"radius"``, ``"fill_height"``
      [m], optional ``"density"`` [kg/m^3] (default 1000), ``"bottom"`` (the tank
      bottom on the segment axis from the segment's mass centre [m]; default the
      segment's base, ``-h/2``), ``"modes"`` (default 1) and ``"kind"``
      (``"pendulum"``, default, or ``"spring"``); or
    * the element itself: ``"mass"``, ``"at"`` (on the segment axis from its mass
      centre [m]) and ``"length"`` (a pendulum hinged there, hanging aft) or
      ``"stiffness"`` (a spring-mass moving across the axis);

    optional ``"name"`` (a tank's modes are ``<name>1``, ``<name>2``, ...; default
    ``"slosh<k>"``) and ``"damping"``. The segment masses ``m`` include their
    propellant: the sloshing masses are moved out of them into the slosh elements,
    so the vehicle's mass, and the thrust acceleration, are unchanged (the segment
    keeps its inertia ``I`` and its mass centre).

    Parameters
    ----------
    n_segments : int
    params : mapping, optional
        As for :func:`segmented_rocket` (joint dashpots ``c``, no ``zeta``).
    tanks : sequence of mapping

    Returns
    -------
    Multibody

    Raises
    ------
    ParameterError
        A tank on a segment that does not exist, with unknown fields, with both or
        neither of the two forms, with bad values, or sloshing masses that are not
        less than their segment's mass.

    See Also
    --------
    segmented_rocket, segrocket.slosh_parameters, segrocket.Multibody

    Examples
    --------
    A liquid-oxygen tank of radius 1.5 m filled to 4 m in the bottom segment of the
    Table 1 rocket:

    >>> from segrocket import rocket_with_slosh
    >>> wet = rocket_with_slosh(3, tanks=[{"segment": 1, "radius": 1.5,
    ...                                    "fill_height": 4.0, "density": 1141.0,
    ...                                    "name": "lox"}])
    >>> wet.numeric().coordinates
    ('theta', 'phi1', 'phi2', 'lox1')
    >>> round(wet.slosh[0].mass), round(wet.bodies[0].mass)  # moved out of segment 1
    (5498, 44502)
    """
    from ._slosh import slosh_parameters
    n = _segments(n_segments, "rocket_with_slosh")
    _refuse_modal(params, "rocket_with_slosh")
    resolved = resolve_any(params, n)
    spec = _rocket_spec(n, resolved)
    acceleration = float(resolved["T"]) / sum(b["mass"] for b in spec["bodies"])
    slosh: list[dict[str, Any]] = []
    for k, tank in enumerate(tanks, start=1):
        where = f"tanks[{k - 1}]"
        if not isinstance(tank, Mapping):
            raise ParameterError(f"{where} must be a mapping, got {type(tank).__name__}")
        unknown = sorted(set(tank) - _TANK_FIELDS)
        if unknown:
            raise ParameterError(f"{where} has unknown field(s) {unknown}; the fields are "
                                 f"{sorted(_TANK_FIELDS)}")
        segment = tank.get("segment")
        if isinstance(segment, bool) or not isinstance(segment, (int, np.integer)) \
                or not 1 <= segment <= n:
            raise ParameterError(f"{where}['segment'] must be a segment number 1..{n}, got "
                                 f"{segment!r}")
        body = spec["bodies"][int(segment) - 1]
        name = tank.get("name", f"slosh{k}")
        geometric = "radius" in tank or "fill_height" in tank
        if geometric == ("mass" in tank):
            raise ParameterError(f"{where} needs either its geometry ('radius', "
                                 f"'fill_height') or its element ('mass' with 'length' or "
                                 f"'stiffness'), not both or neither")
        if geometric:
            if acceleration <= 0:
                raise ParameterError(f"{where} is sized at the thrust acceleration, but the "
                                     f"thrust T is 0: give the element instead")
            missing = [key for key in ("radius", "fill_height") if key not in tank]
            if missing:
                raise ParameterError(f"{where} gives a tank by its geometry but lacks "
                                     f"{missing}")
            sized = slosh_parameters(tank["radius"], tank["fill_height"], acceleration,
                                     modes=tank.get("modes", 1),
                                     density=tank.get("density", 1000.0))
            bottom = tank.get("bottom", -body["length"] / 2)
            entries = sized.elements(body["name"], [bottom, 0.0],
                                     kind=tank.get("kind", "pendulum"), prefix=str(name))
        else:
            entry = {"name": name, "body": body["name"], "at": [tank.get("at", 0.0), 0.0],
                     "mass": tank.get("mass")}
            entry.update({key: tank[key] for key in ("length", "stiffness") if key in tank})
            entries = [entry]
        for entry in entries:
            entry["damping"] = tank.get("damping", 0.0)
            mass = positive_number(f"{where} slosh mass", entry["mass"], error=ParameterError,
                                   unit="kg")
            if not mass < body["mass"]:
                raise ParameterError(f"{where}: the sloshing mass {mass:.6g} kg is not less "
                                     f"than the mass {body['mass']:.6g} kg of segment "
                                     f"{int(segment)} that carries it")
            body["mass"] -= mass
        slosh += entries
    spec["slosh"] = slosh
    spec["name"] = f"{n}-segment rocket with {len(slosh)} slosh mass(es)"
    return Multibody.from_dict(spec)


def hub_with_appendages(*, hub_mass: float = 1000.0, hub_inertia: float = 500.0,
                        hub_size: float = 2.0, panel_mass: float = 50.0,
                        panel_length: float = 4.0, segments: int = 1,
                        stiffness: float = 2.0e3, damping: float = 0.0) -> Multibody:
    """A hub with two symmetric flexible panels, each of ``segments`` hinged segments.

    The hub (a square of side ``hub_size``, its axis ``x``) carries the panels on
    either side (at ``[0, +-hub_size/2]``, pointing along ``+-y``); each panel of
    mass ``panel_mass`` and length ``panel_length`` is cut into ``segments``
    uniform rigid segments (rods: inertia ``m l^2 / 12``) joined to the hub and
    to each other by hinges of ``stiffness`` [N m/rad] and ``damping``. Inputs: a
    reaction-wheel torque ``wheel`` on the hub; sensors: the hub attitude
    ``theta_hub`` and each panel tip's attitude. No thrust.

    Parameters
    ----------
    hub_mass : float
        [kg]
    hub_inertia : float
        About the hub's mass centre [kg m^2].
    hub_size : float
        [m]
    panel_mass, panel_length : float
        Of one panel [kg], [m].
    segments : int
        Rigid segments per panel.
    stiffness : float
        Of every hinge [N m/rad].
    damping : float
        Of every hinge [N m s/rad].

    Returns
    -------
    Multibody

    Raises
    ------
    ParameterError
        Values that are not positive (``damping``: not >= 0), ``segments`` not an
        integer in 1..100.

    See Also
    --------
    segrocket.Multibody, segmented_rocket

    Examples
    --------
    >>> from segrocket import hub_with_appendages
    >>> sat = hub_with_appendages(segments=2)
    >>> len(sat.bodies), sat.numeric().inputs
    (5, ('wheel',))
    """
    values = {name: positive_number(name, value, error=ParameterError)
              for name, value in (("hub_mass", hub_mass), ("hub_inertia", hub_inertia),
                                  ("hub_size", hub_size), ("panel_mass", panel_mass),
                                  ("panel_length", panel_length), ("stiffness", stiffness))}
    positive_number("damping", damping, error=ParameterError, allow_zero=True)
    segments = integer("segments", segments, low=1, high=100, error=ParameterError)
    m = values["panel_mass"] / segments
    length = values["panel_length"] / segments
    half = values["hub_size"] / 2
    bodies: list[dict[str, Any]] = [{"name": "hub", "mass": values["hub_mass"],
                                     "inertia": values["hub_inertia"],
                                     "length": values["hub_size"]}]
    sensors = [{"name": "theta_hub", "body": "hub"}]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        parent, at_parent = "hub", [0.0, sign * half]
        for i in range(1, segments + 1):
            name = f"{side}{i}"
            bodies.append({"name": name, "mass": m, "inertia": m * length ** 2 / 12,
                           "length": length, "parent": parent,
                           "joint": {"at_parent": at_parent, "at_child": [-length / 2, 0.0],
                                     "angle": sign * np.pi / 2 if parent == "hub" else 0.0,
                                     "stiffness": values["stiffness"], "damping": damping,
                                     "name": f"phi_{name}"}})
            parent, at_parent = name, [length / 2, 0.0]
        sensors.append({"name": f"alpha_{side}_tip", "body": f"{side}{segments}"})
    return Multibody.from_dict({
        "bodies": bodies, "torques": [{"name": "wheel", "body": "hub"}], "sensors": sensors,
        "root_coordinate": "theta", "name": f"hub with two {segments}-segment panels"})
