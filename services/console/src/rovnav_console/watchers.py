"""Who watches which vehicle's video (pure core of the bridge's on-demand video subscriptions).

The console subscribes to ``rov/<v>/video/*/jpeg`` only while at least one browser shows vehicle
``<v>``: the video service captures and encodes only while its frame publisher has a matching
subscriber, so a console nobody looks at must not keep the camera busy. :class:`WatchCounts`
counts browsers per vehicle and says when the first one arrives and the last one leaves; the
bridge declares and undeclares the Zenoh subscriber on those transitions.

A browser that shows every vehicle (its outbox has no vehicle filter) counts under
:data:`ALL_VEHICLES`, which stands for the key chunk ``*``.
"""

from __future__ import annotations

from collections import Counter

ALL_VEHICLES = "*"


def video_key(vehicle: str | None) -> str:
    """Key expression of every camera's frames of ``vehicle`` (None: of every vehicle)."""
    return f"rov/{vehicle or ALL_VEHICLES}/video/*/jpeg"


class WatchCounts:
    """Browsers per watched vehicle. Not thread-safe: the bridge serialises calls."""

    def __init__(self) -> None:
        self._counts: Counter[str] = Counter()

    def add(self, vehicle: str | None) -> bool:
        """One more browser shows ``vehicle`` (None: all); True if it is the first."""
        name = vehicle or ALL_VEHICLES
        self._counts[name] += 1
        return self._counts[name] == 1

    def remove(self, vehicle: str | None) -> bool:
        """One browser stopped showing ``vehicle``; True if it was the last. Removing a vehicle
        nobody watches changes nothing and returns False."""
        name = vehicle or ALL_VEHICLES
        if self._counts[name] <= 0:
            del self._counts[name]
            return False
        self._counts[name] -= 1
        if self._counts[name] == 0:
            del self._counts[name]
            return True
        return False

    def watched(self) -> dict[str, int]:
        """``{vehicle or '*': browsers}`` for every watched vehicle."""
        return dict(self._counts)
