"""rovnav contracts: key expressions, payload schemas, session helpers and wire protocols.

Nothing here does I/O at import time; every service imports what it needs from the
submodules (``rovnav.keys``, ``rovnav.messages``, ``rovnav.session``, ``rovnav.protocol``).
"""

__version__ = "0.1.0"
