from rovnav_launcher.cli import main

raise SystemExit(main())
