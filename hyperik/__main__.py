import sys

from hyperik.cli.main import main

sys.exit(main())
