"""rovnav sensor gateway: the navigation module on CAN and the VideoRay ICB on RS-232."""
