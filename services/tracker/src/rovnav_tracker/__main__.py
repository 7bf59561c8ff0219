import sys

from rovnav_tracker.main import main

if __name__ == "__main__":
    sys.exit(main())
