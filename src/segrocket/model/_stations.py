"""Stations along a vehicle: where its sensors and actuators sit, to map them between models.

A *stack* is a description whose bodies form one straight chain along the root's axis
(every joint on the axes, ``y = 0``, with no rest angle), as every segmented rocket is.
Its *stations* are distances along the axis from the base, the stack's lowest end (the
root's lower end, ``x = -length / 2`` in the root's frame, when the stack rises from its
root, as a segmented rocket does) [m]:

* an attitude sensor (or a torque input) reads (acts on) one body, so it covers that
  body's span ``(lo, hi]`` (the bottom body also holds the base, 0); its own station is
  the span's midpoint (a station on a joint belongs to the body below it);
* a lateral thruster and the engine act at a point: their station is that point;
* a slosh sensor is tied to its slosh mass: it has no station and maps by name.

Two models of one vehicle (another number of segments, another distribution) share
stations, not names: ``alpha1`` of a 3-segment model is the bottom third, of a
40-segment model the bottom 40th. A name ``"<stem>@<station>"`` (``"alpha@4.5"``:
the attitude of the body that holds 4.5 m; ``"f@20"``: the thruster nearest 20 m)
names the model's own signal there; the *stem* is the name without its trailing digits
(``alpha`` for ``alpha1..alphaN``, ``f`` for ``f1..fN``). A station that no sensor of
the stem covers is refused. The station written is kept (a point between two thrusters
stays where it was written when the design moves), except for a signal without a number
(the engine's ``delta``), which moves by name: it keeps its own station. To fly a design
on another model, each of the design's signals is moved to its station on that model
(:func:`segrocket.rocket_plant`): a sensor to the body that holds its station, a
thruster to the thruster nearest its station, the engine to the engine.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .._errors import NameLookupError
from .._validation import FrozenDict

__all__ = ["Stations", "stations_of", "is_station_name"]

_STATION = re.compile(r"^\s*([A-Za-z_][A-Za-z_]*?)\s*@\s*(\S+)\s*$")
_STEM = re.compile(r"^(.*?)(\d+)$")
#: Relative tolerance of "the same vehicle" (lengths) and of a station at the top end.
_LENGTH_RTOL = 1e-9


def is_station_name(name: object) -> bool:
    """Whether ``name`` is written ``"<stem>@<station>"``."""
    return isinstance(name, str) and "@" in name


def _stem(name: str) -> str:
    match = _STEM.match(name)
    return match.group(1) if match else name


@dataclass(frozen=True)
class Stations:
    """The stations of a stack's signals (private; see the module notes).

    Attributes
    ----------
    length : float
        Overall length of the stack [m].
    spans : mapping of str to (float, float)
        Signals that cover a body (attitude sensors, torques): the body's span [m].
    points : mapping of str to float
        Signals that act at a point (thrusters, the engine): the station [m].
    """

    length: float
    spans: Mapping[str, tuple[float, float]]
    points: Mapping[str, float]

    def station(self, name: str) -> float | None:
        """The station of a signal (its span's midpoint), None for one without (slosh)."""
        if name in self.spans:
            lo, hi = self.spans[name]
            return 0.5 * (lo + hi)
        return self.points.get(name)

    def _check_station(self, text: str, s: float, kind: str) -> None:
        top = self.length * (1 + _LENGTH_RTOL)
        if not math.isfinite(s) or s < 0 or s > top:
            raise NameLookupError(f"{kind} {text!r}: the station must be a number from 0 to "
                                  f"the vehicle's length {self.length:g} m (from its base)")

    def at(self, stem: str, s: float, names: tuple[str, ...], kind: str,
           text: str = "") -> str:
        """The model's signal of ``stem`` at station ``s`` among ``names``.

        A spanning signal: the one whose body holds ``s`` (``lo < s <= hi``; the bottom
        body also the base). A point signal: the nearest (the lower of two as near).

        Raises
        ------
        NameLookupError
            If ``s`` is outside the vehicle, no signal of that stem has a station, or
            the spanning signals of that stem do not cover ``s`` (beyond rounding).
        """
        text = text or f"{stem}@{s:g}"
        self._check_station(text, s, kind)
        spans = [(n, self.spans[n]) for n in names if n in self.spans and _stem(n) == stem]
        if spans:
            bottom = min(lo for _, (lo, _) in spans)
            for n, (lo, hi) in spans:
                if lo < s <= hi or (lo == bottom and s <= lo):
                    return n
            # no span holds s: the nearest within rounding (the top end, a joint whose
            # two sides were summed apart), else a station these signals do not cover
            tol = _LENGTH_RTOL * self.length
            gap, n = min((max(lo - s, s - hi, 0.0), n) for n, (lo, hi) in spans)
            if gap <= tol:
                return n
            covered = ", ".join(f"{n} {lo:g}..{hi:g} m" for n, (lo, hi) in spans)
            raise NameLookupError(f"{kind} {text!r}: no {kind} {stem!r} covers {s:g} m; "
                                  f"they cover {covered}")
        points = [(n, self.points[n]) for n in names if n in self.points and _stem(n) == stem]
        if points:
            return min(points, key=lambda item: (abs(item[1] - s), item[1]))[0]
        stems = sorted({_stem(n) for n in names if self.station(n) is not None})
        raise NameLookupError(f"{kind} {text!r}: no {kind} {stem!r} with a station; the "
                              f"{kind} stems with stations are {', '.join(stems) or 'none'}")

    def resolve(self, text: str, names: tuple[str, ...], kind: str) -> tuple[str, float]:
        """``(model name, station)`` of a name written ``"<stem>@<station>"``.

        Raises
        ------
        NameLookupError
            A malformed name, a station off the vehicle, or an unknown stem.
        """
        match = _STATION.match(text)
        station = math.nan
        if match:
            try:
                station = float(match.group(2)) + 0.0  # + 0.0: -0 is the base, 0
            except ValueError:
                match = None
        if not match:
            raise NameLookupError(f"{kind} {text!r}: a station name reads <stem>@<station in "
                                  f"m>, e.g. 'alpha@4.5'")
        name = self.at(match.group(1), station, names, kind, text)
        if _stem(name) == name:  # a signal that moves by name (the engine): its own station
            own = self.station(name)
            station = station if own is None else own
        return name, station

    def move(self, name: str, station: float | None, names: tuple[str, ...],
             kind: str) -> str:
        """The name, on this model, of another model's signal ``name`` at ``station``.

        A numbered signal (``alpha3``, ``f2``) moves to this model's signal of its stem at
        ``station``; one without a number (the engine's ``delta``) or without a station
        (a slosh sensor) keeps its name.

        Raises
        ------
        NameLookupError
            If this model has no such signal.
        """
        stem = _stem(name)
        if station is not None and stem != name:
            return self.at(stem, station, names, kind, f"{name} (at {station:g} m)")
        if name not in names:
            raise NameLookupError(f"{kind} {name!r} of the design model maps by name, and "
                                  f"this model has no such {kind}; its {kind}s are "
                                  f"{', '.join(names)}")
        return name


def stations_of(description: Any) -> Stations | None:
    """The stations of a :class:`segrocket.Multibody` that is a stack, else None."""
    from ._multibody import Multibody

    if not isinstance(description, Multibody) or not description.bodies:
        return None
    bodies = {b.name: b for b in description.bodies}
    root = description.bodies[0]
    if root.parent is not None:
        return None
    # the station of each body's frame origin (its mass centre on the axis)
    origin: dict[str, float] = {root.name: 0.5 * root.length}
    pending = list(description.bodies[1:])
    while pending:
        progressed = False
        for body in list(pending):
            if body.parent in origin and body.joint is not None:
                j = body.joint
                if j.at_parent[1] != 0 or j.at_child[1] != 0 or j.angle != 0:
                    return None
                origin[body.name] = origin[body.parent] + j.at_parent[0] - j.at_child[0]
                pending.remove(body)
                progressed = True
        if not progressed:
            return None
    children: dict[str, int] = {}
    for body in description.bodies[1:]:
        children[str(body.parent)] = children.get(str(body.parent), 0) + 1
    if any(count > 1 for count in children.values()):
        return None  # a tree, not a stack
    span = {n: (origin[n] - 0.5 * b.length, origin[n] + 0.5 * b.length)
            for n, b in bodies.items()}
    spans: dict[str, tuple[float, float]] = {}
    points: dict[str, float] = {}
    for sensor in description.sensors:
        if sensor.body is not None:
            spans[sensor.name] = span[sensor.body]
    for torque in description.torques:
        spans[torque.name] = span[torque.body]
    for thruster in description.thrusters:
        points[thruster.name] = origin[thruster.body] + thruster.at[0]
    thrust = description.thrust
    if thrust is not None and thrust.gimbal:
        points[thrust.name] = origin[thrust.body] + thrust.at[0]
    # stations from the stack's lowest end (the root's lower end when the stack rises
    # from the root, as a segmented rocket does)
    base = min(lo for lo, _ in span.values())
    length = max(hi for _, hi in span.values()) - base
    spans = {n: (lo - base, hi - base) for n, (lo, hi) in spans.items()}
    points = {n: x - base for n, x in points.items()}
    return Stations(length, FrozenDict(spans), FrozenDict(points))
