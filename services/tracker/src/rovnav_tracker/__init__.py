"""rovnav tracker: the vehicle's position from an overhead camera (thesis Appendix C, 7.1)."""
