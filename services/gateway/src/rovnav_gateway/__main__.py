import sys

from rovnav_gateway.main import main

sys.exit(main())
