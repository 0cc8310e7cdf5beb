import sys

from windswarm.cli import main

sys.exit(main())
