import sys

from rovnav_gateway.first_neutral import run

sys.exit(run())
