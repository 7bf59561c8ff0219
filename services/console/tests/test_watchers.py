"""WatchCounts: first arrival and last departure per vehicle."""

from __future__ import annotations

from rovnav_console.watchers import WatchCounts, video_key


def test_first_and_last_browser_per_vehicle():
    w = WatchCounts()
    assert w.add("videoray") is True and w.add("videoray") is False
    assert w.add(None) is True  # every vehicle counts as '*'
    assert w.watched() == {"videoray": 2, "*": 1}
    assert w.remove("videoray") is False and w.remove("videoray") is True
    assert w.remove("videoray") is False  # nobody watched it any more: no change
    assert w.remove(None) is True and w.watched() == {}


def test_video_key():
    assert video_key("videoray") == "rov/videoray/video/*/jpeg"
    assert video_key(None) == "rov/*/video/*/jpeg"
