import sys

from rovnav_usbl.main import main

if __name__ == "__main__":
    sys.exit(main())
