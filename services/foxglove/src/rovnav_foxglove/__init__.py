"""rovnav foxglove: a live Foxglove WebSocket server (foxglove.websocket.v1) of rov/** samples."""
