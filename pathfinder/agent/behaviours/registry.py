"""Behaviour names → classes, so priority lists can be plain data in the config."""

from __future__ import annotations

from pathfinder.agent.behaviours.avoid_collision import AvoidCollision
from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.correct_position import CorrectPosition
from pathfinder.agent.behaviours.explore_labyrinth import ExploreLabyrinth
from pathfinder.agent.behaviours.follow_path import FollowPath
from pathfinder.agent.behaviours.give_way import GiveWay
from pathfinder.agent.behaviours.recover import Recover
from pathfinder.agent.behaviours.return_home import ReturnHome
from pathfinder.agent.behaviours.stop_at_beacon_area import StopAtBeaconArea
from pathfinder.agent.behaviours.stop_at_starting_position import StopAtStartingPosition

BEHAVIOURS: dict[str, type[Behaviour]] = {
    cls.name: cls
    for cls in (
        StopAtBeaconArea,
        StopAtStartingPosition,
        Recover,
        AvoidCollision,
        GiveWay,
        CorrectPosition,
        FollowPath,
        ReturnHome,
        ExploreLabyrinth,
    )
}
