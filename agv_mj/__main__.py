import sys

from agv_mj.cli import main

sys.exit(main())
