"""Behaviour names → classes, so priority lists can be plain data in the config."""

from __future__ import annotations

from pathfinder.behaviours.avoid_collision import AvoidCollision
from pathfinder.behaviours.base import Behaviour
from pathfinder.behaviours.correct_position import CorrectPosition
from pathfinder.behaviours.explore_labyrinth import ExploreLabyrinth
from pathfinder.behaviours.follow_path import FollowPath
from pathfinder.behaviours.recover import Recover
from pathfinder.behaviours.return_home import ReturnHome
from pathfinder.behaviours.stop_at_beacon_area import StopAtBeaconArea
from pathfinder.behaviours.stop_at_starting_position import StopAtStartingPosition

BEHAVIOURS: dict[str, type[Behaviour]] = {
    cls.name: cls
    for cls in (
        StopAtBeaconArea,
        StopAtStartingPosition,
        Recover,
        AvoidCollision,
        CorrectPosition,
        FollowPath,
        ReturnHome,
        ExploreLabyrinth,
    )
}
