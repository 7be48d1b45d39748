import sys

from maepetsc.cli.parser import main

sys.exit(main())
