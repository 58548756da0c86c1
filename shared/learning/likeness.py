"""How human-like a giver moves: one definition per quantity, for a person and for the robot.

Each quantity is computed from a :class:`HandoverTrack` (timed giver and receiver hand
positions plus two moments, transfer and release), built either from a recorded human
handover (:meth:`HandoverTrack.from_demonstration`) or from the robot's *physical* hands as
``robot/state`` reported them (:meth:`HandoverTrack.from_samples`). The same functions then
apply to both sides, so a ratio of robot to human compares like with like:

- :func:`hand_speeds` / :func:`peak_speed_mps`: how fast the giver's hands move while holding;
- :func:`reach_duration_s`: how long from the handover start until both hold the object;
- :func:`giver_share`: how much of the closing distance the giver covers;
- :func:`transfer_height_m`: where (how high) the object changes hands, set against the
  human law :meth:`HumanReference.transfer_height_for`: a share of the two people's statures
  (:func:`transfer_height_ratio`).

:class:`HumanReference` condenses the human givers of a training set into those numbers
(it goes into the model card); :func:`human_likeness` compares robot handovers with it and
:func:`path_metrics` compares one robot handover with the one human take it replayed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.data.demonstration import Demonstration
from shared.learning.features import holding_offset
from shared.learning.metrics import dtw_m, rmse_m

SPEED_RATE_HZ = 100.0
"""Uniform grid every track is resampled onto before speeds are estimated."""
SPEED_SMOOTHING_S = 0.1
"""Span of the centred moving average applied to positions before differentiating."""

_HAND_FIELDS = ("giver_left", "giver_right", "receiver_left", "receiver_right")


@dataclass(frozen=True)
class HandoverTrack:
    """One handover's hands, as timed samples [s, m] from the handover start to its end.

    ``transfer_index``: first sample at which giver and receiver both hold the object
    (None: the handover never got there). ``release_index``: last sample at which the
    giver still holds it (None: the giver never held it). Stamps must increase but need
    not be uniform. Arrays are read-only.
    """

    time_s: NDArray[np.float64]
    giver_left: NDArray[np.float64]
    giver_right: NDArray[np.float64]
    receiver_left: NDArray[np.float64]
    receiver_right: NDArray[np.float64]
    transfer_index: int | None
    release_index: int | None
    receiver_height_m: float | None = None
    """The receiver's stature [m] when known: what the human transfer-height law is a function of."""
    giver_height_m: float | None = None
    """The giver's stature [m] when known (a person's; a robot's track leaves it to the reference)."""

    def __post_init__(self) -> None:
        time_s = np.array(self.time_s, dtype=float)
        n = time_s.shape[0] if time_s.ndim == 1 else 0
        if n < 2 or not np.all(np.isfinite(time_s)) or np.any(np.diff(time_s) <= 0):
            raise ValueError("time_s must be 1-D, finite and strictly increasing, with >= 2 samples")
        time_s.setflags(write=False)
        object.__setattr__(self, "time_s", time_s)
        for name in _HAND_FIELDS:
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite with shape ({n}, 3), got {arr.shape}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name in ("transfer_index", "release_index"):
            index = getattr(self, name)
            if index is not None and not (isinstance(index, (int, np.integer)) and 0 <= index < n):
                raise ValueError(f"{name} must be None or a sample index in 0..{n - 1}, got {index!r}")
            object.__setattr__(self, name, None if index is None else int(index))

    @classmethod
    def from_demonstration(cls, demo: Demonstration) -> HandoverTrack:
        """A human handover: transfer at the first transfer-labelled frame; the giver holds
        from the start of the take to the last transfer-labelled frame."""
        transfer = np.flatnonzero(demo.phase == 1)
        first, last = (int(transfer[0]), int(transfer[-1])) if transfer.size else (None, None)
        return cls(demo.time_s, demo.giver_left, demo.giver_right, demo.receiver_left, demo.receiver_right,
                   transfer_index=first, release_index=last, receiver_height_m=demo.receiver_height_m,
                   giver_height_m=demo.giver_height_m)

    @classmethod
    def from_samples(
        cls, time_s: NDArray[np.float64], giver_left: NDArray[np.float64], giver_right: NDArray[np.float64],
        receiver_left: NDArray[np.float64], receiver_right: NDArray[np.float64], *,
        giver_holds: NDArray[np.bool_], receiver_holds: NDArray[np.bool_], receiver_height_m: float | None = None,
    ) -> HandoverTrack:
        """A robot handover from timed state samples (stamps may jitter).

        ``giver_holds[i]``: the robot holds the object at sample i (any gripper, as
        ``SimState.robot_holds``); ``receiver_holds[i]``: the receiver holds it with both
        hands (``SimState.receiver_holds``). Transfer is the first sample where the
        receiver holds, release the last sample where the robot holds.
        """
        giver_holds, receiver_holds = np.asarray(giver_holds, dtype=bool), np.asarray(receiver_holds, dtype=bool)
        n = len(np.asarray(time_s))
        if giver_holds.shape != (n,) or receiver_holds.shape != (n,):
            raise ValueError(f"giver_holds and receiver_holds must have shape ({n},), "
                             f"got {giver_holds.shape} and {receiver_holds.shape}")
        took, held = np.flatnonzero(receiver_holds), np.flatnonzero(giver_holds)
        return cls(time_s, giver_left, giver_right, receiver_left, receiver_right,
                   transfer_index=int(took[0]) if took.size else None,
                   release_index=int(held[-1]) if held.size else None, receiver_height_m=receiver_height_m)

    @property
    def giver_centre(self) -> NDArray[np.float64]:
        """Midpoint of the giver's hands (T, 3)."""
        return 0.5 * (self.giver_left + self.giver_right)

    @property
    def receiver_centre(self) -> NDArray[np.float64]:
        """Midpoint of the receiver's hands (T, 3)."""
        return 0.5 * (self.receiver_left + self.receiver_right)


@dataclass(frozen=True)
class HandSpeeds:
    """Speeds [m/s] of the giver's hands on a uniform grid of times [s] (same clock as the track)."""

    time_s: NDArray[np.float64]
    left_mps: NDArray[np.float64]
    right_mps: NDArray[np.float64]


def hand_speeds(track: HandoverTrack, *, receiver: bool = False) -> HandSpeeds:
    """Giver (or, with ``receiver``, receiver) hand speeds by one estimator for people and
    robot alike.

    Positions are linearly interpolated onto a uniform ``SPEED_RATE_HZ`` grid from the first
    stamp, smoothed by a centred moving average spanning ``SPEED_SMOOTHING_S`` (11 samples),
    then differentiated by central differences. Speeds are reported only where the whole
    window fits (from 0.05 s after the first sample to 0.05 s before the last), so marker
    noise at 120 Hz and bus jitter in the stamps do not count as motion.
    """
    half = int(round(0.5 * SPEED_SMOOTHING_S * SPEED_RATE_HZ))
    duration_s = float(track.time_s[-1] - track.time_s[0])
    grid = track.time_s[0] + np.arange(int(duration_s * SPEED_RATE_HZ + 1e-9) + 1) / SPEED_RATE_HZ
    if len(grid) < 2 * half + 2:
        raise ValueError(f"a track of {duration_s:.3f} s is too short for speeds (needs {(2 * half + 1) / SPEED_RATE_HZ:.2f} s)")
    window = np.full(2 * half + 1, 1.0 / (2 * half + 1))
    speeds = []
    hands = (track.receiver_left, track.receiver_right) if receiver else (track.giver_left, track.giver_right)
    for hand in hands:
        on_grid = np.stack([np.interp(grid, track.time_s, hand[:, k]) for k in range(3)], axis=1)
        smooth = np.stack([np.convolve(on_grid[:, k], window, mode="valid") for k in range(3)], axis=1)
        speeds.append(np.linalg.norm(np.gradient(smooth, 1.0 / SPEED_RATE_HZ, axis=0), axis=1))
    return HandSpeeds(grid[half:-half], speeds[0], speeds[1])


def peak_speed_mps(track: HandoverTrack) -> float:
    """Highest :func:`hand_speeds` of either giver hand while the giver holds the object
    (grid times up to the release sample); NaN when the giver never holds."""
    if track.release_index is None:
        return math.nan
    speeds = hand_speeds(track)
    holding = speeds.time_s <= track.time_s[track.release_index] + 1e-9
    if not holding.any():
        return math.nan
    return float(max(speeds.left_mps[holding].max(), speeds.right_mps[holding].max()))


def receiver_peak_speed_mps(track: HandoverTrack) -> float:
    """Highest :func:`hand_speeds` of either receiver hand during the reach (grid times up to
    the transfer sample): how fast the person taking the object comes; NaN without transfer.
    The same estimator as the giver's, so a synthetic receiver is judged against the data's."""
    if track.transfer_index is None:
        return math.nan
    speeds = hand_speeds(track, receiver=True)
    reaching = speeds.time_s <= track.time_s[track.transfer_index] + 1e-9
    if not reaching.any():
        return math.nan
    return float(max(speeds.left_mps[reaching].max(), speeds.right_mps[reaching].max()))


def reach_duration_s(track: HandoverTrack) -> float:
    """Time from the handover start (first sample) to the transfer sample; NaN without transfer."""
    if track.transfer_index is None:
        return math.nan
    return float(track.time_s[track.transfer_index] - track.time_s[0])


def giver_share(track: HandoverTrack) -> float:
    """Giver's share of the closing distance: giver hand-centre displacement / (giver +
    receiver hand-centre displacement), each the straight distance between the first and
    the transfer sample; NaN without transfer or when neither moved."""
    if track.transfer_index is None:
        return math.nan
    i = track.transfer_index
    giver = float(np.linalg.norm(track.giver_centre[i] - track.giver_centre[0]))
    receiver = float(np.linalg.norm(track.receiver_centre[i] - track.receiver_centre[0]))
    return giver / (giver + receiver) if giver + receiver > 0 else math.nan


def transfer_height_m(track: HandoverTrack) -> float:
    """Height (z) of the giver's hand centre at the transfer sample; NaN without transfer."""
    if track.transfer_index is None:
        return math.nan
    return float(track.giver_centre[track.transfer_index, 2])


def transfer_height_ratio(tracks: list[HandoverTrack]) -> float | None:
    """Median over ``tracks`` of transfer height / (giver + receiver stature); None when a
    track misses a stature or a transfer.

    Why a share of the two statures: on ``data/demos`` (28 handovers, 3 pairs, givers
    1.59-1.95 m, receivers 1.55-1.67 m) it leaves 2.4 cm rms, a least-squares line in both
    statures' sum 2.35 cm, one in the receiver's alone 3.7 cm (docs/learning.md). The share
    has one parameter, so one training pair can teach it, and a taller giver or receiver
    both raise the meeting point, as they do in the data.
    """
    ratios = []
    for track in tracks:
        if track.giver_height_m is None or track.receiver_height_m is None or track.transfer_index is None:
            return None
        ratios.append(transfer_height_m(track) / (track.giver_height_m + track.receiver_height_m))
    return _median(ratios) if ratios else None


@dataclass(frozen=True)
class HumanReference:
    """The human givers of a set of demonstrations, by the definitions above.

    ``peak_speed_mps``, ``reach_duration_s``, ``giver_share``, ``receiver_peak_speed_mps``:
    medians over the demonstrations (the last the receivers', to judge a synthetic one by). Transfer height is a share of the two statures
    (:func:`transfer_height_ratio`): ``transfer_height_ratio * (giver_height_m + h)`` for a
    receiver of stature h, where ``giver_height_m`` is the giver a robot stands in for (the
    model's training givers). Without statures in the dataset the ratio is None and every
    receiver gets ``transfer_height_median_m``. Stature, not a hand height: in the loop a
    handover can start while the receiver still carries the previous object, but the person
    is as tall.
    """

    peak_speed_mps: float
    reach_duration_s: float
    giver_share: float
    receiver_peak_speed_mps: float
    transfer_height_ratio: float | None
    transfer_height_median_m: float
    giver_height_m: float | None
    n_demonstrations: int
    pairs: tuple[str, ...]

    def __post_init__(self) -> None:
        if self.n_demonstrations < 1:
            raise ValueError("a human reference needs at least one demonstration")
        if self.transfer_height_ratio is not None and not 0.0 < self.transfer_height_ratio < 1.0:
            raise ValueError(f"transfer_height_ratio must be in (0, 1) or None, got {self.transfer_height_ratio!r}")
        object.__setattr__(self, "pairs", tuple(str(p) for p in self.pairs))

    @classmethod
    def from_demonstrations(cls, demos: list[Demonstration], giver_height_m: float | None = None) -> HumanReference:
        """The reference of ``demos``; each must have transfer-labelled frames.
        ``giver_height_m``: the giver a robot stands in for (default: the demos' median giver)."""
        if not demos:
            raise ValueError("a human reference needs at least one demonstration")
        unlabelled = [d.name for d in demos if not np.any(d.phase == 1)]
        if unlabelled:
            raise ValueError(f"demonstrations without a transfer phase: {unlabelled}")
        tracks = [HandoverTrack.from_demonstration(d) for d in demos]
        ratio = transfer_height_ratio(tracks)
        if giver_height_m is None and ratio is not None:
            giver_height_m = _median([float(t.giver_height_m) for t in tracks])  # type: ignore[arg-type]
        return cls(
            peak_speed_mps=_median([peak_speed_mps(t) for t in tracks]),
            reach_duration_s=_median([reach_duration_s(t) for t in tracks]),
            giver_share=_median([giver_share(t) for t in tracks]),
            receiver_peak_speed_mps=_median([receiver_peak_speed_mps(t) for t in tracks]),
            transfer_height_ratio=ratio, transfer_height_median_m=_median([transfer_height_m(t) for t in tracks]),
            giver_height_m=giver_height_m, n_demonstrations=len(demos), pairs=tuple(sorted({d.pair for d in demos})),
        )

    def transfer_height_for(self, receiver_height_m: float | None) -> float:
        """The human givers' transfer height [m] for a receiver this tall [m]: NaN when the law
        needs a stature nobody gave."""
        if self.transfer_height_ratio is None:
            return self.transfer_height_median_m
        if receiver_height_m is None or self.giver_height_m is None:
            return math.nan
        return self.transfer_height_ratio * (self.giver_height_m + float(receiver_height_m))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (for the model card)."""
        return {name: (list(self.pairs) if name == "pairs" else getattr(self, name)) for name in self.__dataclass_fields__}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> HumanReference:
        """Inverse of :meth:`to_dict`; names missing or unknown keys."""
        expected = set(cls.__dataclass_fields__)
        missing, unknown = sorted(expected - set(data)), sorted(set(data) - expected)
        if missing or unknown:
            raise ValueError(f"human reference: missing keys {missing}, unknown keys {unknown}")
        return cls(**{**data, "pairs": tuple(data["pairs"]), "n_demonstrations": int(data["n_demonstrations"])})


def human_likeness(tracks: list[HandoverTrack], reference: HumanReference) -> dict[str, Any]:
    """Robot handovers against the human reference: the demo summary's ``human_likeness``.

    ``peak_speed_ratio`` and ``reach_duration_ratio``: median over the robot's handovers
    divided by the human median; ``giver_share`` (robot median) beside ``giver_share_human``;
    ``transfer_height_error_m``: median of (robot transfer height - human law's height for
    that handover's receiver), signed, and ``transfer_height_abs_error_m`` of its magnitude;
    ``receiver_peak_speed_ratio``: the (synthetic or replayed) receiver's median reach peak
    speed over the data's receivers', so the person the robot is measured with is checked too.
    Handovers without transfer (failed) are left out of the medians and counted in
    ``skipped``; a value that cannot be computed is None (JSON null).
    """
    rows: list[dict[str, Any]] = []
    for index, track in enumerate(tracks):
        if track.transfer_index is None:
            rows.append({"index": index, "transferred": False})
            continue
        height_m = transfer_height_m(track)
        reference_m = reference.transfer_height_for(track.receiver_height_m)
        rows.append({
            "index": index, "transferred": True, "peak_speed_mps": peak_speed_mps(track),
            "reach_duration_s": reach_duration_s(track), "giver_share": giver_share(track),
            "receiver_peak_speed_mps": receiver_peak_speed_mps(track), "transfer_height_m": height_m,
            "receiver_height_m": track.receiver_height_m,
            "transfer_height_human_m": reference_m, "transfer_height_error_m": height_m - reference_m,
        })
    done = [r for r in rows if r["transferred"]]
    peak = _median([r["peak_speed_mps"] for r in done])
    reach = _median([r["reach_duration_s"] for r in done])
    errors = [r["transfer_height_error_m"] for r in done]
    receiver_peak = _median([r["receiver_peak_speed_mps"] for r in done])
    return {
        "peak_speed_ratio": _json(peak / reference.peak_speed_mps),
        "reach_duration_ratio": _json(reach / reference.reach_duration_s),
        "giver_share": _json(_median([r["giver_share"] for r in done])),
        "giver_share_human": _json(reference.giver_share),
        "transfer_height_error_m": _json(_median(errors)),
        "transfer_height_abs_error_m": _json(_median([abs(e) for e in errors])),
        "peak_speed_mps": _json(peak), "peak_speed_human_mps": _json(reference.peak_speed_mps),
        "reach_duration_s": _json(reach), "reach_duration_human_s": _json(reference.reach_duration_s),
        "receiver_peak_speed_ratio": _json(receiver_peak / reference.receiver_peak_speed_mps),
        "receiver_peak_speed_mps": _json(receiver_peak),
        "receiver_peak_speed_human_mps": _json(reference.receiver_peak_speed_mps),
        "n_handovers": len(done), "skipped": len(rows) - len(done),
        "per_handover": [{k: _json(v) if isinstance(v, float) else v for k, v in r.items()} for r in rows],
    }


def path_metrics(robot: HandoverTrack, human: Demonstration) -> dict[str, Any]:
    """The robot's hand path against the human giver of the take it replayed.

    Both are aligned at their handover start (first sample) and compared at the
    demonstration's stamps over the shorter of the two durations, the robot's hands
    linearly interpolated there: ``path_rmse_m`` and ``path_dtw_m`` of the (T, 6) hands
    (:func:`~shared.learning.metrics.rmse_m`, :func:`~shared.learning.metrics.dtw_m`),
    ``compared_s`` the duration compared, and ``arrival_time_error_s`` = robot
    :func:`reach_duration_s` - human :func:`reach_duration_s` (None without transfer).

    Like with like: the robot's hands are its TCPs, which hold the object in its centre
    plane, while a person's hand markers sit on the back of the hands, behind the object
    (7 cm in x in ``data/demos``). The human hands are therefore moved by the take's
    offset from their centre to the object's (:func:`~shared.learning.features.holding_offset`), so both paths
    say where the object is held; ``handover demo --receiver-demo`` starts the robot there.
    """
    human_s = human.time_s - human.time_s[0]
    compared_s = min(float(human_s[-1]), float(robot.time_s[-1] - robot.time_s[0]))
    keep = human_s <= compared_s + 1e-9
    at_s = robot.time_s[0] + human_s[keep]
    pred = np.hstack([np.stack([np.interp(at_s, robot.time_s, hand[:, k]) for k in range(3)], axis=1)
                      for hand in (robot.giver_left, robot.giver_right)])
    ref = np.hstack([human.giver_left[keep], human.giver_right[keep]]) + np.tile(holding_offset(human), 2)
    arrival_s = reach_duration_s(robot) - reach_duration_s(HandoverTrack.from_demonstration(human))
    return {"path_rmse_m": rmse_m(pred, ref), "path_dtw_m": dtw_m(pred, ref), "compared_s": compared_s,
            "arrival_time_error_s": _json(arrival_s)}


def _median(values: list[float]) -> float:
    """Median of the finite values; NaN when there is none."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    return float(np.median(finite)) if finite.size else math.nan


def _json(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None
