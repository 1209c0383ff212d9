import sys

from rollingrobots.cli import main

sys.exit(main())
