"""Wire protocols: navigation-module CAN frames (DBC), ADIS16354 words, the pressure chain,
VideoRay Pro III RS-232 (ROVCOM) and OS4000-T compass sentences, plus frame rotations."""
