import sys

from rovnav_estimator.main import main

sys.exit(main())
