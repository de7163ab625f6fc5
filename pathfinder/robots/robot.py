"""What a robot module hands the rest of the package: its profile, arena and agent settings.

The agent settings are data (section → field → value), not code, so a robot
module needs nothing from the agent and the layers stay one-way: the maze
reader and the simulators read a robot's facts, and the agent never sees a
robot module, only the ``AgentConfig`` it is given.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TypeVar

from pydantic import BaseModel

from pathfinder.config import ArenaConfig, RobotConfig

Config = TypeVar("Config", bound=BaseModel)


@dataclass(frozen=True)
class Robot:
    """One robot: its profile (``config``), its arena's geometry and the agent settings it needs.

    ``tuned`` holds, per agent section, the values the robot's build changes; a
    user's own setting of one of them (anything but the default) wins.  ``sections``
    are agent sections the build sets whole (the robot profile itself among them,
    unless the build is the models' defaults).
    """

    name: str
    config: RobotConfig
    arena: ArenaConfig
    tuned: Mapping[str, Mapping[str, object]] = field(default_factory=dict)
    sections: Mapping[str, BaseModel] = field(default_factory=dict)

    def agent_config(self, base: Config) -> Config:
        """``base`` (an AgentConfig or a RunConfig) set up for this robot.

        Only what the build changes is touched; everything else (speeds, strategy,
        budget) stays the user's.
        """
        update: dict[str, object] = dict(self.sections)
        for name, values in self.tuned.items():
            section: BaseModel = getattr(base, name)
            defaults = type(section)()
            keep = {k: v for k, v in values.items() if getattr(section, k) == getattr(defaults, k)}
            for k, v in keep.items():  # a nested section (motion.known_route): only its fields
                if isinstance(v, Mapping):
                    keep[k] = getattr(section, k).model_copy(update=dict(v))
            update[name] = section.model_copy(update=keep)
        return base.model_copy(update=update) if update else base
