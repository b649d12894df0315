"""The stage (pure: a fake live room and fake guests): take, swap and restore, each written once."""

from __future__ import annotations

import pytest

from ispace_viz.app.stage import TRANSITIONS, Move, Show, Stage


class FakeTarget:
    def __init__(self) -> None:
        self.camera = ((0.0, -5.0, 5.0), (0.0, 0.0, 0.0))

    def camera_pose(self):
        return self.camera

    def set_camera(self, pos, look) -> None:
        self.camera = (tuple(pos), tuple(look))


class FakeScene:
    def __init__(self, room=(10.0, 8.0)) -> None:
        self.room = room


class FakeLive:
    def __init__(self) -> None:
        self.target = FakeTarget()
        self.scene = FakeScene()
        self.playing = True
        self.visible = True

    def pause(self) -> None:
        self.playing = False

    def resume(self) -> None:
        self.playing = True

    def set_live_visible(self, visible: bool) -> None:
        self.visible = visible


class FakeGuest:
    def __init__(self) -> None:
        self.left = 0
        self.reframed = 0

    def leave(self) -> None:
        self.left += 1

    def reframe(self) -> None:
        self.reframed += 1


@pytest.fixture
def stage():
    live = FakeLive()
    st = Stage(live)
    guests = {Show.REPLAY: FakeGuest(), Show.COMPARE: FakeGuest()}
    for show, g in guests.items():
        st.register(show, g)
    return st, live, guests


def test_every_pair_of_shows_has_one_move():
    shows = list(Show)
    assert {(a, b) for a in shows for b in shows if a is not b} == set(TRANSITIONS)
    assert all(m is Move.TAKE for (a, _), m in TRANSITIONS.items() if a is Show.LIVE)


def test_take_and_restore_bring_the_live_room_back_as_it_was(stage):
    st, live, guests = stage
    st.show(Show.REPLAY)
    assert st.showing is Show.REPLAY and not live.playing and not live.visible
    live.target.camera = ((9.0, 9.0, 9.0), (1.0, 1.0, 0.0))  # the replay framed its rooms
    assert st.back(Show.REPLAY)
    assert st.showing is Show.LIVE and live.playing and live.visible and guests[Show.REPLAY].left == 1
    assert live.target.camera == ((0.0, -5.0, 5.0), (0.0, 0.0, 0.0))
    assert not st.back(Show.REPLAY)  # it no longer has the room


def test_a_paused_live_run_stays_paused(stage):
    st, live, _ = stage
    live.playing = False
    st.show(Show.COMPARE)
    st.back(Show.COMPARE)
    assert not live.playing and live.visible


def test_a_guest_replacing_another_keeps_what_the_live_room_was(stage):
    st, live, guests = stage
    st.show(Show.COMPARE)
    live.target.camera = ((7.0, 7.0, 7.0), (0.0, 0.0, 0.0))  # the compare's framing
    st.show(Show.REPLAY)
    assert guests[Show.COMPARE].left == 1 and not live.visible and not live.playing
    assert not st.back(Show.COMPARE)  # the compare has left: only the replay can give the room back
    st.back(Show.REPLAY)
    assert live.playing and live.target.camera == ((0.0, -5.0, 5.0), (0.0, 0.0, 0.0))


def test_a_new_live_room_under_a_guest_is_framed_for_the_way_back(stage):
    st, live, guests = stage
    st.show(Show.REPLAY)
    live.visible = True  # a scene load rebuilt the live nodes
    live.target.camera = ((3.0, -2.0, 4.0), (2.0, 2.0, 0.0))  # and framed its new room
    st.on_live_scene(FakeScene((4.0, 4.0)))
    assert not live.visible and guests[Show.REPLAY].reframed == 1
    st.on_live_scene(FakeScene((4.0, 4.0)))  # same room: nothing to frame
    assert guests[Show.REPLAY].reframed == 1
    st.back(Show.REPLAY)
    assert live.target.camera == ((3.0, -2.0, 4.0), (2.0, 2.0, 0.0))


def test_a_show_registers_once(stage):
    st, _, _ = stage
    with pytest.raises(ValueError):
        st.register(Show.REPLAY, FakeGuest())
    with pytest.raises(ValueError):
        st.register(Show.LIVE, FakeGuest())
