"""rovnav console: the operator's web console (FastAPI + a Zenoh bridge + a plain-JS UI)."""
