import sys

from rovnav_sim.main import main

sys.exit(main())
