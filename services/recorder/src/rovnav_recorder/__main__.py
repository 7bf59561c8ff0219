from rovnav_recorder.main import main

raise SystemExit(main())
