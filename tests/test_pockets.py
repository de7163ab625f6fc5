"""The pocket behind another robot's start: a robot that has finished stays in its start
cell for good, and shuts in whatever explores behind it (docs/agent.md, sixteenth round).

On the default lab robot 5's start (4, 1) is the only way into the south-west corner; on
our emulator (five robots, seeds 6 and 9) robot 2 explored in there while robot 5 drove
home, robot 5 finished, and robot 2 backed off to (2, 2) "to let (4, 1) by" until its time
ran out.
"""

from agent_helpers import at, context

from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.behaviours.give_way import GiveWay
from pathfinder.agent.behaviours.stop_at_starting_position import StopAtStartingPosition
from pathfinder.agent.config import AgentConfig, BudgetConfig, ObstacleConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.types import Cell, EdgeState, Heading


def _wait_s(ctx) -> float:  # type: ignore[no-untyped-def]
    """The hold, by the defaults (main has no such setting: no hold)."""
    return getattr(ctx.config.obstacles, "home_pocket_wait_s", 0.0)


def _quiet_s(ctx) -> float:  # type: ignore[no-untyped-def]
    """How long the hold lasts with nothing seen (main: its whole wait)."""
    return getattr(ctx.config.obstacles, "home_pocket_quiet_s", 0.0) or _wait_s(ctx)


def _walls_but(gmap: GridMap, ways: list[tuple[Cell, Heading]]) -> None:
    """Every side a wall, but ``ways``; every cell visited."""
    for cell in gmap.cells():
        gmap.visit(cell)
        for side in Heading:
            if gmap.contains(side.step(cell)):
                gmap.set_connection(cell, side, EdgeState.OCCUPIED, 3)
    for cell, side in ways:
        gmap.set_connection(cell, side, EdgeState.FREE, 3)


# Five by two: the corridor (0, 1)-(1, 1)-(2, 1), turning south to (2, 0), on to the
# junction (3, 0), whose branches are (4, 0) and (3, 1).  Home is (1, 1); (0, 1) west of
# it is a pocket whose only way out is home; the target lies at (4, 0).
_L = [
    ((0, 1), Heading.E),
    ((1, 1), Heading.E),
    ((2, 1), Heading.S),
    ((2, 0), Heading.E),
    ((3, 0), Heading.E),
    ((3, 0), Heading.N),
]


def _home(
    *, company: bool = True, seen: dict[Cell, float] | None = None, **obstacles: object
) -> tuple[object, StopAtStartingPosition]:
    """Home at 100 s; ``seen``: when something not a wall was last seen in which cells."""
    config = AgentConfig(obstacles=ObstacleConfig(**obstacles))
    ctx = context(
        at((1, 1), Heading.W), size=(5, 2), start=(1, 1), phase=Phase.RETURNING, config=config
    )
    _walls_but(ctx.map, _L)
    ctx.map.mark_target((4, 0))
    ctx.target_cell = (4, 0)
    ctx.company = company
    ctx.still_cycles = 3
    ctx.elapsed = 100.0
    ctx.seen_at = {} if seen is None else seen
    return ctx, StopAtStartingPosition()


def _arrive(ctx, behaviour: StopAtStartingPosition) -> None:  # type: ignore[no-untyped-def]
    assert behaviour.test(ctx)
    behaviour.execute(ctx)


class TestThePocketBehindAStart:
    def test_a_start_that_is_the_only_way_into_a_dead_end_shuts_it(self) -> None:
        from pathfinder.agent.planner import pocket_behind  # new: main has none

        ctx, _ = _home()
        assert pocket_behind(ctx.map, (1, 1), (4, 0)) == {(0, 1)}

    def test_a_start_with_a_known_way_round_shuts_nothing(self) -> None:
        from pathfinder.agent.planner import pocket_behind

        ctx, _ = _home()
        ctx.map.set_connection((0, 1), Heading.S, EdgeState.FREE, 3)  # (0, 0) ...
        ctx.map.set_connection((0, 0), Heading.E, EdgeState.FREE, 3)  # ... to (1, 0) ...
        ctx.map.set_connection((1, 0), Heading.E, EdgeState.FREE, 3)  # ... to the bend
        assert pocket_behind(ctx.map, (1, 1), (4, 0)) == frozenset()

    def test_where_a_robot_shut_in_may_be_seen_behind_and_near_the_start(self) -> None:
        from pathfinder.agent.planner import pocket_cells  # new: main has none

        ctx, _ = _home()
        assert pocket_cells(ctx.map, (1, 1), (4, 0)) == {(0, 1), (1, 1)}
        near = pocket_cells(ctx.map, (1, 1), (4, 0), near=2)
        assert near == {(0, 1), (1, 1), (2, 1), (2, 0)}  # two moves on: round the bend


class TestHoldingOffFinishing:
    """Back home with company, a robot whose start shuts a pocket stands there awake a
    while: what comes out of the pocket is let out, not shut in for good."""

    def test_it_does_not_finish_at_once_and_lets_out_what_comes_out_of_the_pocket(self) -> None:
        ctx, behaviour = _home()
        _arrive(ctx, behaviour)
        assert ctx.phase is Phase.RETURNING and ctx.standing_by  # awake, no stall
        ctx.elapsed += _quiet_s(ctx) / 2
        _arrive(ctx, behaviour)
        assert ctx.phase is Phase.RETURNING
        ctx.sighted = ((0, 1),)  # the explorer is back at the pocket's mouth
        assert not behaviour.test(ctx)  # room is made: GiveWay drives
        assert ctx.give_way == (0, 1)

    def test_it_finishes_once_the_wait_is_over(self) -> None:
        ctx, behaviour = _home()
        _arrive(ctx, behaviour)
        ctx.elapsed += _wait_s(ctx) + 0.1
        _arrive(ctx, behaviour)
        assert ctx.phase is Phase.HOME and not ctx.standing_by

    def test_never_past_the_time_limit(self) -> None:
        ctx, behaviour = _home()
        budget = BudgetConfig(time_limit_s=ctx.elapsed + 10.0, margin_s=5.0)
        ctx.config = ctx.config.model_copy(update={"budget": budget})
        _arrive(ctx, behaviour)
        assert ctx.phase is Phase.RETURNING
        ctx.elapsed += 5.0
        _arrive(ctx, behaviour)
        assert ctx.phase is Phase.HOME  # the limit less its margin: home all the same

    def test_alone_it_finishes_at_once(self) -> None:
        ctx, behaviour = _home(company=False)
        _arrive(ctx, behaviour)
        assert ctx.phase is Phase.HOME

    def test_a_start_that_shuts_nothing_finishes_at_once(self) -> None:
        ctx, behaviour = _home()
        ctx.map.set_connection((1, 1), Heading.W, EdgeState.OCCUPIED, 3)  # no pocket
        _arrive(ctx, behaviour)
        assert ctx.phase is Phase.HOME


class TestTheHoldOnlyWhileNeeded:
    """The map cannot tell a pocket from a side never explored, and most starts that look
    like a pocket's mouth shut nobody in: the hold ends once nothing was seen behind the
    start or near it for ``obstacles.home_pocket_quiet_s`` (twentieth round)."""

    def _at(self, ctx, behaviour, elapsed: float) -> Phase:  # type: ignore[no-untyped-def]
        ctx.elapsed = elapsed
        _arrive(ctx, behaviour)
        return ctx.phase

    def test_nothing_seen_it_finishes_once_quiet_that_long(self) -> None:
        ctx, behaviour = _home(home_pocket_quiet_s=10.0)
        _arrive(ctx, behaviour)
        assert self._at(ctx, behaviour, 109.9) is Phase.RETURNING and ctx.standing_by
        assert self._at(ctx, behaviour, 110.1) is Phase.HOME and not ctx.standing_by

    def test_by_the_defaults_a_hold_with_nothing_seen_is_shorter_than_the_wait(self) -> None:
        ctx, behaviour = _home()
        _arrive(ctx, behaviour)
        assert self._at(ctx, behaviour, 100.0 + _wait_s(ctx) - 0.1) is Phase.HOME

    def test_seen_before_it_came_home_counts_from_the_arrival(self) -> None:
        ctx, behaviour = _home(seen={(0, 1): 60.0}, home_pocket_quiet_s=10.0)
        _arrive(ctx, behaviour)
        assert self._at(ctx, behaviour, 109.9) is Phase.RETURNING
        assert self._at(ctx, behaviour, 110.1) is Phase.HOME

    def test_seen_in_the_pocket_while_holding_keeps_it(self) -> None:
        ctx, behaviour = _home(home_pocket_quiet_s=10.0)
        _arrive(ctx, behaviour)
        ctx.elapsed = 108.0
        ctx.see(((0, 1),))  # glimpsed in the pocket
        ctx.see(())
        assert self._at(ctx, behaviour, 117.9) is Phase.RETURNING
        assert self._at(ctx, behaviour, 118.1) is Phase.HOME

    def test_seen_near_the_mouth_keeps_it_seen_far_does_not(self) -> None:
        for cell, held in (((2, 0), True), ((4, 0), False)):  # two moves off; three
            ctx, behaviour = _home(seen={cell: 108.0}, home_pocket_quiet_s=10.0)
            _arrive(ctx, behaviour)
            phase = self._at(ctx, behaviour, 112.0)
            assert (phase is Phase.RETURNING) is held, cell

    def test_never_past_the_wait(self) -> None:
        ctx, behaviour = _home(home_pocket_quiet_s=10.0)
        _arrive(ctx, behaviour)
        ctx.seen_at[(0, 1)] = 100.0 + _wait_s(ctx)
        assert self._at(ctx, behaviour, 100.0 + _wait_s(ctx) + 0.1) is Phase.HOME

    def test_off_it_holds_the_whole_wait(self) -> None:
        ctx, behaviour = _home(home_pocket_quiet_s=0.0)
        _arrive(ctx, behaviour)
        assert self._at(ctx, behaviour, 100.0 + _wait_s(ctx) - 0.1) is Phase.RETURNING


class TestAPlaceToPassAtAJunction:
    """Round a bend of a corridor the robot it makes room for follows it: the place to
    pass is off the line at a junction, where the other can drive by."""

    def _making_room(
        self, undecided: tuple[Cell, Heading] | None = None, **obstacles: object
    ) -> GiveWay:
        ctx, behaviour = _home(**obstacles)
        if undecided is not None:
            ctx.map.set_connection(*undecided, EdgeState.UNDEFINED, 3)
        _arrive(ctx, behaviour)
        ctx.sighted = ((0, 1),)
        assert not behaviour.test(ctx)
        give_way = GiveWay()
        assert give_way.test(ctx)
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.BACKING
        self.ctx = ctx
        return give_way

    def test_off_the_line_at_the_junction_not_round_the_bend(self) -> None:
        give_way = self._making_room()  # the default
        assert give_way.detail == f"to {self.ctx.map.report((4, 0))}"

    def test_without_the_rule_it_stops_round_the_bend(self) -> None:
        give_way = self._making_room(pass_at_junction=False)
        assert give_way.detail == f"to {self.ctx.map.report((2, 0))}"

    def test_a_bend_with_a_side_never_decided_passes_for_a_junction(self) -> None:
        """(2, 0)'s west side left undecided: three sides not walls, so the bend counts."""
        give_way = self._making_room(undecided=((2, 0), Heading.W))
        assert give_way.detail == f"to {self.ctx.map.report((3, 0))}"  # round the bend only

    def test_a_bend_it_has_been_in_counts_its_sides_known_open(self) -> None:
        give_way = self._making_room(undecided=((2, 0), Heading.W), junction_seen_sides=True)
        assert give_way.detail == f"to {self.ctx.map.report((4, 0))}"  # past the junction
