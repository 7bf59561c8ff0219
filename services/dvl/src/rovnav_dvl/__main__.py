import sys

from rovnav_dvl.main import main

if __name__ == "__main__":
    sys.exit(main())
