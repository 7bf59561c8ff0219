import sys

from rovnav_mavlink.main import main

if __name__ == "__main__":
    sys.exit(main())
