import sys

from rovnav_video.main import main

if __name__ == "__main__":
    sys.exit(main())
