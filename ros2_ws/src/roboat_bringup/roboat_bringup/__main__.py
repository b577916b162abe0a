import sys

from roboat_bringup.cli import main

sys.exit(main())
