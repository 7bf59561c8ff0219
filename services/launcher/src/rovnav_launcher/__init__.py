"""The ``rovnav`` command line: run the whole system (``up``), one service (``run``), record and
replay samples, and the compose files generated from the same service table."""
