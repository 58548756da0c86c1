"""Building the mocap service's source from configuration and flags."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from shared.data.demonstration import Demonstration
from shared.errors import ConfigError, DatasetError
from shared.mocap import (
    DemonstrationReplay,
    MocapSource,
    NatNetClient,
    NatNetClientConfig,
    ReactiveReceiver,
    ReceiverParams,
    ReceiverPerHandover,
    ReplayConfig,
    varied_receiver_params,
)
from shared.mocap.replay_reach import ReplayThenReceiver, receiver_like

SOURCES = ("synthetic", "replay", "replay-reach", "natnet")
CLOCKS = ("sim", "wall")


@dataclass(frozen=True)
class MocapConfig:
    """Which source feeds ``mocap/receiver``, and its parameters.

    synthetic: the reactive receiver; ``varied`` draws a new person per handover
        (seeded), ``receiver_height_m`` fixes the height (arm span = height).
    replay: the receiver of a demonstration file in the dataset's CSV layout, looped.
    replay-reach: that receiver's reach from every handover start until its hands are at
        the robot's object, then a synthetic receiver built like it takes hold
        (``shared.mocap.replay_reach``).
    natnet: a live OptiTrack Motive server (see docs/mocap.md for rigid body names).

    ``clock``: ``sim`` steps the source once per ``robot/state``, at the state's simulated
    time (``shared.mocap.clock``), so a simulator behind real time slows the person alike;
    ``wall`` steps it at the control rate by the wall clock. None: ``sim``, except for a live
    person (natnet), who moves in wall-clock time whatever the simulator does.
    """

    source: str = "synthetic"
    varied: bool = True
    seed: int = 0
    receiver_height_m: float | None = None
    demo: str | None = None
    clock: str | None = None
    natnet: NatNetClientConfig = field(default_factory=NatNetClientConfig)

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ConfigError(f"mocap.source={self.source!r}; valid: {', '.join(SOURCES)}")
        if self.source in ("replay", "replay-reach") and not self.demo:
            raise ConfigError(f"mocap.source={self.source} needs a demonstration file (--demo FILE)")
        if self.clock not in (None, *CLOCKS):
            raise ConfigError(f"mocap.clock={self.clock!r}; valid: {', '.join(CLOCKS)} (or null: sim unless natnet)")
        if self.clock == "sim" and self.source == "natnet":
            raise ConfigError("mocap.clock=sim with natnet: a live person moves in wall-clock time; use mocap.clock: wall")

    @property
    def on_robot_clock(self) -> bool:
        """Whether frames follow the robot's states (``clock`` sim) rather than the wall clock."""
        return self.clock == "sim" or (self.clock is None and self.source != "natnet")


def receiver_params(config: MocapConfig, index: int) -> ReceiverParams:
    """The synthetic receiver of handover ``index``: varied per handover, or one fixed person."""
    fixed: dict[str, object] = {}
    if config.receiver_height_m is not None:
        fixed = {"height_m": config.receiver_height_m, "arm_span_m": config.receiver_height_m}
    if config.varied:
        return varied_receiver_params(config.seed + index, 1, **fixed)[0]
    return ReceiverParams(seed=config.seed + index, **fixed)


def first_handover(path: str | Path) -> Demonstration:
    """The first handover of a dataset CSV take (the one replay plays), with its people's
    statures when the take sits in a dataset that has the measurements file."""
    from shared.data.dataset import load_take, measurements_near

    demonstrations, _ = load_take(Path(path), measurements=measurements_near(path))
    if not demonstrations:
        raise DatasetError(f"{path} holds no usable handover")
    return demonstrations[0]


def build_source(config: MocapConfig) -> MocapSource:
    """The configured source; a varied synthetic receiver is a new person every handover."""
    if config.source == "synthetic" and config.varied:
        return ReceiverPerHandover(lambda index: receiver_params(config, index))
    if config.source == "synthetic":
        return ReactiveReceiver(receiver_params(config, 0))
    if config.source == "replay":
        return DemonstrationReplay(first_handover(config.demo), ReplayConfig(at_end="loop"))
    if config.source == "replay-reach":
        demonstration = first_handover(config.demo)
        return ReplayThenReceiver(demonstration, receiver_like(demonstration, seed=config.seed))
    client = NatNetClient(config.natnet)
    client.connect()
    return client
