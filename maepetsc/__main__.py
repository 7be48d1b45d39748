import sys

from maepetsc.cli import main

sys.exit(main())
