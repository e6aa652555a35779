"""Geometry, inertia and working mode of a 3-RRR planar parallel manipulator.

Defaults are Table 1 of the source paper. The conventions (base triangle, vertex angles, the
meaning of the working mode) are those of docs/design.md:

- base joints A1 = (0, 0), A2 = (s, 0), A3 = (s/2, s sqrt(3)/2) for a base side s [m];
- platform vertex i at P + R(phi) r (cos a_i, sin a_i), a = (210, 330, 90) deg, r the
  circumradius [m];
- working mode +1 for limb i: the passive elbow angle beta_i lies in (0, pi); -1: in (-pi, 0).
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from numbers import Real
from pathlib import Path

import numpy as np

from ..atomic import write_text
from ..errors import InvalidInput, InvalidType, as_scalar

_NAME = re.compile(r"[A-Za-z0-9_.+%-]+")
"""Characters allowed in `RobotParams.name`."""
MAX_INERTIA_ERROR = 100.0
"""Largest relative mass and inertia error (x101): beyond it the model is no longer the robot."""
_UNITS = {"length": "m", "circumradius": "m", "mass": "kg", "inertia_z": "kg m^2"}


def _positive_fields(owner: str, body) -> None:
    """Check that every field of the dataclass `body` is a finite number > 0; store floats."""
    for f in fields(body):
        value = as_scalar(f"{owner}.{f.name}", getattr(body, f.name), above=0.0,
                          unit=_UNITS[f.name])
        object.__setattr__(body, f.name, value)


@dataclass(frozen=True)
class LinkParams:
    """A straight link of a limb, modelled as a uniform rod.

    Attributes:
        length: joint-to-joint length [m].
        mass: mass [kg], centre of mass at mid-link.
        inertia_z: moment of inertia about the normal to the plane through the centre of
            mass [kg m^2].
    """

    length: float
    mass: float
    inertia_z: float

    def __post_init__(self):
        _positive_fields("link", self)


@dataclass(frozen=True)
class PlatformParams:
    """The moving platform, an equilateral triangle.

    Attributes:
        circumradius: distance from the centre P to each vertex B_i [m].
        mass: mass [kg], centre of mass at P.
        inertia_z: moment of inertia about the normal through P [kg m^2].
    """

    circumradius: float
    mass: float
    inertia_z: float

    def __post_init__(self):
        _positive_fields("platform", self)


@dataclass(frozen=True)
class RobotParams:
    """Everything that defines one 3-RRR manipulator.

    Attributes:
        base_side: side of the equilateral base triangle A1 A2 A3 [m].
        active: the three actuated (proximal) links, l_i1.
        distal: the three passive (distal) links, l_i2.
        platform: the moving platform.
        working_mode: per limb, +1 for beta_i in (0, pi), -1 for beta_i in (-pi, 0).
        gravity: gravity vector in the world frame [m/s^2]; the plane of motion is XY, so
            the default (0, 0, -9.81) exerts no joint torque.
        name: a label for reports.
    """

    base_side: float = 0.5
    active: LinkParams = field(default_factory=lambda: LinkParams(0.25, 0.468, 2.438e-3))
    distal: LinkParams = field(default_factory=lambda: LinkParams(0.1667, 0.312, 0.722e-3))
    platform: PlatformParams = field(
        default_factory=lambda: PlatformParams(0.125, 0.234, 1.8281e-3)
    )
    working_mode: tuple[int, int, int] = (1, 1, 1)
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    name: str = "paper"

    def __post_init__(self):
        name = self.name
        # the name goes into the URDF (an XML comment and attributes): keep it to characters
        # that need no escaping there, and no "--", which would end the comment
        if not (isinstance(name, str) and 0 < len(name) <= 64 and _NAME.fullmatch(name)
                and "--" not in name):
            raise InvalidInput("params.name", name, "1 to 64 characters from [A-Za-z0-9_.+%-] "
                               "(letters, digits, '_', '.', '+', '%', '-'), without '--'")
        object.__setattr__(self, "base_side",
                           as_scalar("params.base_side", self.base_side, above=0.0, unit="m"))
        for name, kind in (("active", LinkParams), ("distal", LinkParams),
                           ("platform", PlatformParams)):
            if not isinstance(getattr(self, name), kind):
                raise InvalidType(f"params.{name}", getattr(self, name), f"a {kind.__name__}")
        mode = _tuple_or_empty(self.working_mode)
        if len(mode) != 3 or any(
            not isinstance(m, Real) or isinstance(m, bool) or m not in (-1, 1) for m in mode
        ):
            raise InvalidInput("params.working_mode", self.working_mode,
                               "three values, each +1 or -1")
        object.__setattr__(self, "working_mode", tuple(int(m) for m in mode))
        gravity = _tuple_or_empty(self.gravity)
        if len(gravity) != 3:
            raise InvalidInput("params.gravity", self.gravity, "three finite numbers [m/s^2]")
        object.__setattr__(self, "gravity", tuple(
            as_scalar(f"params.gravity[{i}]", g, unit="m/s^2") for i, g in enumerate(gravity)))
        if self.platform.circumradius * math.sqrt(3) >= self.base_side:
            raise InvalidInput(
                "params.platform.circumradius", self.platform.circumradius,
                f"a radius below base_side/sqrt(3) = {self.base_side / math.sqrt(3):.4g} m "
                f"(platform smaller than base)")

    @property
    def reach(self) -> tuple[float, float]:
        """Interval of distances |A_i B_i| a limb can span: (|l1 - l2|, l1 + l2) [m]."""
        l1, l2 = self.active.length, self.distal.length
        return abs(l1 - l2), l1 + l2

    @property
    def base_joints(self) -> np.ndarray:
        """Positions A_i of the actuated joints in the world frame, shape (3, 2) [m]."""
        s = self.base_side
        return np.array([[0.0, 0.0], [s, 0.0], [0.5 * s, 0.5 * math.sqrt(3) * s]])

    @property
    def nominal_pose(self) -> np.ndarray:
        """Default assembly hint: the paper's circle centre scaled with the base (x, y, phi)."""
        k = self.base_side / 0.5
        return np.array([0.21 * k, 0.21 * k, 0.0])

    def scaled(self, factor: float, name: str | None = None) -> RobotParams:
        """Return a geometrically similar robot (same material): lengths x factor,
        masses x factor^3, inertias x factor^5."""
        s = as_scalar("factor", factor, above=0.0, below=1e3)
        m, i = s**3, s**5

        def link(p):
            return replace(p, length=p.length * s, mass=p.mass * m, inertia_z=p.inertia_z * i)

        return replace(
            self,
            base_side=self.base_side * s,
            active=link(self.active),
            distal=link(self.distal),
            platform=replace(
                self.platform,
                circumradius=self.platform.circumradius * s,
                mass=self.platform.mass * m,
                inertia_z=self.platform.inertia_z * i,
            ),
            name=name or f"{self.name}x{factor:g}",
        )

    def with_inertia_error(self, fraction: float, name: str | None = None) -> RobotParams:
        """Return the same geometry with every mass and inertia multiplied by (1 + fraction),
        fraction in (-1, `MAX_INERTIA_ERROR`]."""
        k = 1.0 + as_scalar("inertia error fraction", fraction, above=-1.0,
                            maximum=MAX_INERTIA_ERROR)

        def body(p):
            return replace(p, mass=p.mass * k, inertia_z=p.inertia_z * k)

        return replace(
            self,
            active=body(self.active),
            distal=body(self.distal),
            platform=body(self.platform),
            name=name or f"{self.name}{fraction:+.0%}",
        )

    def to_dict(self) -> dict:
        """Return a plain nested dict (TOML/JSON friendly)."""
        data = asdict(self)
        data["working_mode"] = list(self.working_mode)
        data["gravity"] = list(self.gravity)
        return data

    @classmethod
    def from_dict(cls, data: dict) -> RobotParams:
        """Build from a nested dict as written by `to_dict`; unknown keys are an error."""
        if not isinstance(data, dict):
            raise InvalidType("params", data, "a table/object of parameter fields")
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise InvalidInput("params fields", sorted(unknown), f"fields among {sorted(known)}")
        kwargs = dict(data)
        for name, kind in (
            ("active", LinkParams),
            ("distal", LinkParams),
            ("platform", PlatformParams),
        ):
            if name in kwargs:
                kwargs[name] = _sub(kind, name, kwargs[name])
        for name in ("working_mode", "gravity"):
            if name in kwargs:
                if not isinstance(kwargs[name], (list, tuple)):
                    raise InvalidType(f"params.{name}", kwargs[name], "a list")
                kwargs[name] = tuple(kwargs[name])
        return cls(**kwargs)

    def save(self, path: str | Path) -> None:
        """Write to `path` atomically, as TOML (.toml) or JSON (.json)."""
        path = Path(path)
        if path.suffix == ".toml":
            import tomli_w

            write_text(path, tomli_w.dumps(self.to_dict()))
        elif path.suffix == ".json":
            write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")
        else:
            raise InvalidInput("params file", path.name, "a name ending in .toml or .json")

    @classmethod
    def load(cls, path: str | Path) -> RobotParams:
        """Read a file written by `save` (TOML or JSON, by extension).

        Raises:
            InvalidInput: the file is missing, unreadable, not TOML/JSON or holds invalid
                parameters (the message names the field).
        """
        path = Path(path)
        if path.suffix not in (".toml", ".json"):
            raise InvalidInput("params file", path.name, "a name ending in .toml or .json")
        try:
            text = path.read_text()
            data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
        except OSError as exc:
            raise InvalidInput("params file", str(path),
                               f"a readable file ({exc.strerror or exc})") from None
        except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InvalidInput("params file", str(path), f"valid TOML or JSON ({exc})") from None
        except RecursionError:  # the parsers recurse once a level: refuse, do not crash
            raise InvalidInput("params file", str(path), "TOML or JSON nested at most a few "
                               "hundred levels deep") from None
        return cls.from_dict(data)


def _tuple_or_empty(value) -> tuple:
    """Return tuple(value), or () when value is not iterable (then validation rejects it)."""
    try:
        return tuple(value)
    except TypeError:
        return ()


def _sub(kind, name: str, value):
    if isinstance(value, kind):
        return value
    allowed = sorted(f.name for f in fields(kind))
    if not isinstance(value, dict):
        raise InvalidType(f"params.{name}", value, f"a table with the fields {allowed}")
    if set(value) != set(allowed):
        raise InvalidInput(f"params.{name}", sorted(value), f"exactly the fields {allowed}")
    try:
        return kind(**value)
    except InvalidInput as exc:  # "link.mass" becomes "params.active.mass"
        field_name = exc.name.rsplit(".", 1)[-1]
        raise InvalidInput(f"params.{name}.{field_name}", exc.value, exc.expected) from None


PROFILES = ("paper", "prototype")


def profile(name: str) -> RobotParams:
    """Return a named parameter set.

    - ``paper``: Table 1 of the source paper.
    - ``prototype``: the desk prototype of the servo experiment, Table 1 scaled by 0.7
      (geometric similarity: lengths x 0.7, masses x 0.7^3, inertias x 0.7^5), so that the
      line P1 (0.175, 0.101) -> P2 (0.215, 0.101) m is inside its workspace.
    """
    if name == "paper":
        return RobotParams()
    if name == "prototype":
        return RobotParams().scaled(0.7, name="prototype")
    raise InvalidInput("profile", name, f"one of {', '.join(PROFILES)}")
