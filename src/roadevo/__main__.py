import sys

from roadevo.cli.main import main

sys.exit(main())
