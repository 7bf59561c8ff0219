from rovnav_foxglove.main import main

raise SystemExit(main())
