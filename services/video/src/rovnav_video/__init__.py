"""rovnav video: camera capture to JPEG frames on Zenoh, idle while nobody watches."""
