import sys

from rovnav_lab.faults.cli import main

sys.exit(main())
