from rovnav_pilot.main import main

if __name__ == "__main__":
    raise SystemExit(main())
