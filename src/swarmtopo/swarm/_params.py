"""Simulation parameters of the stochastic swarm (paper Sec. III and V-A)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from .._gate import MAX_RECORDS, MAX_ROBOT_STEPS
from .._validate import check_int, check_number
from ..errors import ParameterError

__all__ = ["SimulationParams", "LEGACY_SEMANTICS"]

#: Relative tolerance for "record_interval is a multiple of dt" and for counting steps.
_MULTIPLE_RTOL = 1e-9

#: The step-based semantics of the first releases (version 0.1), bit for bit: ``p_turn`` per
#: integration step, the compass every step, slip and encoder noise per second of motion.
#: ``SimulationParams(**{**LEGACY_SEMANTICS, ...})`` gives them; ``--legacy-motion`` on the
#: command line. Logs written by version 0.1 carry no value for the newer fields: they were
#: simulated with these.
LEGACY_SEMANTICS: dict[str, float | None] = {
    "turn_interval": None,
    "motion_noise": 1e-5,
    "motion_noise_per_m": 0.0,
    "encoder_noise": 0.02,
    "encoder_noise_per_m": 0.0,
    "compass_interval": None,
}


@dataclass(frozen=True)
class SimulationParams:
    """Parameters of a simulated swarm deployment.

    All values are SI: metres, seconds, radians. Instances are immutable and validated on
    construction (:meth:`validate` raises :class:`~swarmtopo.errors.ParameterError`).

    **Two semantics.** By default turning is a Poisson process (`p_th` applies per
    `turn_interval` = 1 s), the compass reads every `compass_interval` = 0.1 s, and the slip W
    and the encoder error grow with the distance travelled (`motion_noise_per_m`,
    `encoder_noise_per_m`; wheel slip), so every statistic of the true motion and
    of the odometry is independent of `dt` (up to the discretisation of collisions: a blocked
    robot waits one step), and makes the slip and encoder drift a property of the distance
    travelled (wheel slip), whatever the speed. The heading noise (rad^2/s) and the compass
    (readings per second) still act per second, so the part of the drift that comes from
    heading errors (about 30 % of the position variance at 0.2 m/s with the defaults) grows a
    little slower per metre for a slower robot. :data:`LEGACY_SEMANTICS` lists the values of
    the old semantics; ``SimulationParams(**{**LEGACY_SEMANTICS, ...})`` keeps them whatever
    the defaults.

    Attributes
    ----------
    n_robots : int
        Number of point robots N. Default 50 (paper Sec. V-A: "50 point robots").
    duration : float
        Deployment time T, s. Default 160 s (Sec. V-A: "over a time period of 160 s"). The
        simulation runs ``floor(duration / dt)`` steps (up to a 1e-9 relative tolerance).
    dt : float
        Integration step Delta t of Eq. (1), s. Default 0.1 s. The paper does not state
        Delta t (Sec. III only names it); 0.1 s makes one step 2 cm at 0.2 m/s, a third of the
        sensing radius, so collision checks cannot jump over another robot.
    speed : float
        Constant robot speed v, m/s. Default 0.2 m/s (Sec. V-A: "an average speed of
        v = 0.2 m/s").
    p_turn : float
        Probability p_th (Sec. III) that a robot picks a new heading, uniform in [-pi, pi],
        over one `turn_interval` (default 1 s; per step of `dt` when that is None). Default 0.2
        (Sec. V-A: "p_th = 0.2").
    sensing_radius : float
        Range, m, within which a robot detects another robot. Default 0.06 m (Sec. V-A:
        "a sensing radius of 0.06 m").
    record_interval : float
        Time between two records of (t, mean, covariance), s; must be a whole multiple of
        `dt`. Default 1 s. Sec. III says only "at fixed time intervals"; 1 s gives 161
        records per robot over 160 s.
    motion_noise : float
        Intensity q of the time-driven part of the motion noise W(t) of Eq. (1), m^2/s: each
        step in which the robot moves adds ``N(0, q * dt)`` to each coordinate. Default 0
        (the slip is per metre: `motion_noise_per_m`); 1e-5 m^2/s in :data:`LEGACY_SEMANTICS`.
        Sec. V-A sets cov(W) to "a diagonal matrix with 0.1 on the diagonal" without units and
        without relating it to Delta t. Read literally in m^2 per step it would be a 0.32 m
        standard deviation per 2 cm step, which is not a robot; we read it as 0.1 cm^2 =
        1e-5 m^2 per second of motion (the legacy value; by default the same 1e-5 m^2/s at
        0.2 m/s, charged per metre) and apply it as a Wiener process (variance proportional to
        dt). After 160 s of motion this gives a 4 cm standard deviation per axis from W alone.
        A robot that stays put has no slip.
    compass_noise : float
        Standard deviation of each compass reading of the heading, rad. Default 0.05 rad
        (about 3 degrees, a cheap magnetometer). Not given in the paper; Sec. III only says
        that the robots measure their orientation with a compass.
    heading_noise : float
        Intensity of the random walk of the true heading (gyro drift, turn and wheel-slip
        errors), rad^2/s: each step the heading changes by the commanded turn plus
        ``N(0, heading_noise * dt)``. Default 1e-3 rad^2/s (0.03 rad after 1 s without a
        compass). Not given in the paper.
    encoder_noise : float
        Relative standard deviation of the wheel-encoder distance of one step: the encoder
        reads ``v*dt + N(0, (encoder_noise*v*dt)^2)`` when the robot moves, exactly 0 when it
        does not. Default 0 (the encoder error is per metre: `encoder_noise_per_m`); 0.02 (2 %)
        in :data:`LEGACY_SEMANTICS`. Not given in the paper (Sec. III: "wheel encoders").
        Per step, so the distance error over a fixed path shrinks with `dt`; see
        `encoder_noise_per_m`.
    start_band : float
        Robots start at random free positions within this distance, m, of the boundary of
        the domain box (for a map_server map: of the bounding box of its free pixels).
        Default 0.1 m. Sec. V-A says only "placed at random positions near the domain
        boundary". If the band cannot hold `n_robots` robots more than `sensing_radius`
        apart, it is widened (doubled, as often as needed) for the robots that do not fit.
    turn_interval : float or None
        Time base of `p_turn`, s. Default 1 s (see below). None: `p_turn` is the probability of a new
        heading per integration step `dt`, so the turn rate is about ``p_turn / dt`` and
        changes with `dt`. A value tau > 0: turns are a Poisson process whose probability of
        at least one turn in tau seconds is `p_turn`, i.e. a hazard of
        ``-ln(1 - p_turn) / tau`` per second and a per-step probability
        ``1 - (1 - p_turn) ** (dt / tau)``; runs between turns are exponential with mean
        ``tau / -ln(1 - p_turn)`` s (4.48 s, 0.9 m at 0.2 m/s, for p_turn = 0.2 and tau = 1 s)
        whatever `dt`. The paper does not give its Delta t.
    motion_noise_per_m : float
        Distance-driven part of W, m^2/m: each step in which the robot moves adds
        ``N(0, motion_noise_per_m * v * dt)`` to each coordinate, on top of the `motion_noise`
        term; a robot gathers this variance per metre travelled whatever its speed (wheel
        slip). Default 5e-5 m^2/m: at 0.2 m/s, the drift of the paper reading 1e-5 m^2/s
        (0.1 cm^2 per second of motion).
    encoder_noise_per_m : float
        Distance-driven encoder error, m^2/m: the distance read in a step in which the robot
        moves gets an extra ``N(0, encoder_noise_per_m * v * dt)`` (its variance adds to the
        `encoder_noise` term), so the error of the odometer over a path of L metres has
        variance ``encoder_noise_per_m * L`` whatever `dt` and the speed. Default 8e-6 m^2/m,
        equal to a 2 % per-step noise at 0.2 m/s and dt = 0.1 s.
    compass_interval : float or None
        Time between two compass readings fused by the EKF, s; a whole multiple of `dt`.
        Default 0.1 s (10 Hz); an interval shorter than `dt` reads every step. None: every step, so the heading estimate (and through it the
        position drift) improves as `dt` shrinks.
    """

    n_robots: int = 50
    duration: float = 160.0
    dt: float = 0.1
    speed: float = 0.2
    p_turn: float = 0.2
    sensing_radius: float = 0.06
    record_interval: float = 1.0
    motion_noise: float = 0.0
    compass_noise: float = 0.05
    heading_noise: float = 1e-3
    encoder_noise: float = 0.0
    start_band: float = 0.1
    turn_interval: float | None = 1.0
    motion_noise_per_m: float = 5e-5
    encoder_noise_per_m: float = 8e-6
    compass_interval: float | None = 0.1

    def __post_init__(self) -> None:
        self.validate()

    # ------------------------------------------------------------------ validation

    def validate(self) -> None:
        """Check every field.

        Raises
        ------
        ParameterError
            Naming the field, what was expected and what arrived: a non-integer or
            non-positive `n_robots`; a non-finite or non-numeric value; a non-positive `dt`,
            `duration`, `record_interval`, `compass_noise`, `start_band`, `turn_interval` or
            `compass_interval`; a negative `speed`, `sensing_radius`, `motion_noise`,
            `heading_noise`, `encoder_noise`, `motion_noise_per_m` or `encoder_noise_per_m`;
            `p_turn` outside [0, 1]; `dt` longer than `duration`; `record_interval` longer
            than `duration`; `record_interval` or `compass_interval` not a whole multiple of
            `dt`.
        """
        try:
            check_int(self.n_robots, "SimulationParams.n_robots", low=1)
        except ParameterError:
            raise ParameterError(f"SimulationParams.n_robots: expected a positive integer, got {self.n_robots!r}") from None
        for name, expected, low_open in _NUMERIC_FIELDS:
            _check_field(self, name, expected, low_open=low_open)
        _check_field(self, "p_turn", "a probability in [0, 1]", low_open=False, high=1.0)
        for name in ("turn_interval", "compass_interval"):
            if getattr(self, name) is not None:
                _check_field(self, name, "None or a positive number of seconds", low_open=True)
        if self.dt > self.duration * (1 + _MULTIPLE_RTOL):
            raise ParameterError(
                f"SimulationParams.dt: expected a step no longer than duration ({self.duration!r} s), got {self.dt!r} s"
            )
        if self.record_interval > self.duration * (1 + _MULTIPLE_RTOL):
            raise ParameterError(
                f"SimulationParams.record_interval: expected at most duration ({self.duration!r} s) so that "
                f"something is recorded after t = 0, got {self.record_interval!r} s"
            )
        _check_multiple(self, "record_interval")
        if self.compass_interval is not None and self.compass_interval > self.dt:
            _check_multiple(self, "compass_interval")  # at most every step: a shorter interval reads every step
        self._check_size()

    def _check_size(self) -> None:
        """The run is bounded: at most MAX_ROBOT_STEPS robot-steps and MAX_RECORDS records."""
        robots = min(self.n_robots, MAX_ROBOT_STEPS + 1)  # an int of 400 digits is no float
        steps = self.duration / self.dt * robots
        if not math.isfinite(steps) or steps > MAX_ROBOT_STEPS * (1 + _MULTIPLE_RTOL) + robots:
            raise ParameterError(
                f"SimulationParams: expected at most {MAX_ROBOT_STEPS:.0e} robot-steps (n_robots x duration / dt), got "
                f"{robots} x {self.duration!r} / {self.dt!r} = {steps:.3g}; use a larger dt, a shorter "
                f"duration or fewer robots")
        records = self.n_records * self.n_robots
        if records > MAX_RECORDS:
            raise ParameterError(
                f"SimulationParams: expected at most {MAX_RECORDS} records (n_robots x duration / record_interval), "
                f"got {records}; use a longer record_interval, a shorter duration or fewer robots")

    # ------------------------------------------------------------------ derived values

    @property
    def n_steps(self) -> int:
        """Number of integration steps, ``floor(duration / dt)`` up to a 1e-9 tolerance."""
        ratio = self.duration / self.dt
        return max(1, math.floor(ratio * (1 + _MULTIPLE_RTOL)))

    @property
    def record_every(self) -> int:
        """Steps between two records, ``record_interval / dt`` (an integer >= 1)."""
        return max(1, round(self.record_interval / self.dt))

    @property
    def n_records(self) -> int:
        """Records per robot, including the one at t = 0."""
        return self.n_steps // self.record_every + 1

    @property
    def compass_every(self) -> int:
        """Steps between two compass readings (1 when `compass_interval` is None or at most `dt`)."""
        if self.compass_interval is None:
            return 1
        return max(1, round(self.compass_interval / self.dt))

    @property
    def turn_probability(self) -> float:
        """Probability that a robot not blocked draws a new heading at the start of a step.

        ``p_turn`` itself when `turn_interval` is None, else
        ``1 - (1 - p_turn) ** (dt / turn_interval)``.

        Examples
        --------
        >>> round(SimulationParams().turn_probability, 6)  # p_turn = 0.2 per second, dt = 0.1 s
        0.022067
        >>> SimulationParams(turn_interval=None).turn_probability
        0.2
        """
        if self.turn_interval is None:
            return float(self.p_turn)
        if self.p_turn in (0, 1):
            return float(self.p_turn)
        return -math.expm1(math.log1p(-self.p_turn) * (self.dt / self.turn_interval))

    @property
    def turn_rate(self) -> float:
        """Hazard of a random turn, 1/s: ``-ln(1 - p_turn)`` per `turn_interval` (or per `dt`).

        ``inf`` when ``p_turn = 1``. The mean run between random turns is ``1 / turn_rate``
        seconds (without collisions).
        """
        base = self.dt if self.turn_interval is None else self.turn_interval
        return -math.log1p(-self.p_turn) / base if self.p_turn < 1 else math.inf

    @property
    def step_slip_variance(self) -> float:
        """Variance of each coordinate of W in a step with motion, m^2.

        ``motion_noise * dt + motion_noise_per_m * speed * dt``; the simulator and the EKF
        both use this value, so the filter's noise model is the simulated one.
        """
        return self.motion_noise * self.dt + self.motion_noise_per_m * (self.speed * self.dt)

    @property
    def step_encoder_sd(self) -> float:
        """Standard deviation of the encoder distance of a step with motion, m."""
        per_step = self.encoder_noise * self.speed * self.dt
        if self.encoder_noise_per_m == 0:
            return per_step
        return math.sqrt(per_step**2 + self.encoder_noise_per_m * (self.speed * self.dt))

    # ------------------------------------------------------------------ (de)serialisation

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-serialisable ``{name: int, float or None}`` mapping (all of them)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = int(value) if f.name == "n_robots" else (None if value is None else float(value))
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, legacy: bool = False) -> SimulationParams:
        """Build parameters from a mapping such as :meth:`to_dict`'s.

        Missing keys keep their defaults. Pass ``legacy=True`` for the metadata of a log
        written by version 0.1, whose missing fields take their :data:`LEGACY_SEMANTICS` value.

        Raises
        ------
        ParameterError
            For an unknown key or an invalid value.
        """
        if not isinstance(data, dict):
            raise ParameterError(f"SimulationParams.from_dict: expected a mapping, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(map(str, data)) - known)
        if unknown:
            raise ParameterError(
                f"SimulationParams: unknown parameter(s) {', '.join(map(repr, unknown))}; expected some of {', '.join(sorted(known))}"
            )
        return cls(**{**LEGACY_SEMANTICS, **data}) if legacy else cls(**data)


#: (field, what the message says is expected, whether 0 is refused) of the plain numeric fields.
_NUMERIC_FIELDS: tuple[tuple[str, str, bool], ...] = (
    ("duration", "a positive number of seconds", True),
    ("dt", "a positive number of seconds", True),
    ("speed", "a non-negative speed in m/s", False),
    ("sensing_radius", "a non-negative radius in metres", False),
    ("record_interval", "a positive number of seconds", True),
    ("motion_noise", "a non-negative noise intensity in m^2/s", False),
    ("compass_noise", "a positive standard deviation in radians", True),
    ("heading_noise", "a non-negative noise intensity in rad^2/s", False),
    ("encoder_noise", "a non-negative relative standard deviation", False),
    ("start_band", "a positive distance in metres", True),
    ("motion_noise_per_m", "a non-negative variance per metre travelled in m^2/m", False),
    ("encoder_noise_per_m", "a non-negative variance per metre travelled in m^2/m", False),
)


def _check_field(params: SimulationParams, name: str, expected: str, *, low_open: bool,
                 high: float | None = None) -> None:
    """`check_number` on one field (>= 0, or > 0 with `low_open`), with the field's own wording."""
    value = getattr(params, name)
    try:
        check_number(value, f"SimulationParams.{name}", low=0.0, high=high, low_open=low_open)
    except ParameterError as err:
        hint = " (YAML reads 1e-5 as text: write 1.0e-5)" if "YAML" in str(err) else ""
        raise ParameterError(f"SimulationParams.{name}: expected {expected}, got {value!r}{hint}") from None


def _check_multiple(params: SimulationParams, name: str) -> None:
    """`name` (s) must be a whole multiple (>= 1) of `dt`."""
    value = getattr(params, name)
    ratio = value / params.dt
    nearest = round(ratio)
    if nearest < 1 or abs(ratio - nearest) > _MULTIPLE_RTOL * max(1.0, ratio):
        raise ParameterError(
            f"SimulationParams.{name}: expected a whole multiple of dt = {params.dt!r} s, got "
            f"{value!r} s ({ratio:.6g} steps)"
        )
