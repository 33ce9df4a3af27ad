import sys

from posecast.cli import main

sys.exit(main())
