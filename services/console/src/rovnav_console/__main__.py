import sys

from rovnav_console.main import main

sys.exit(main())
