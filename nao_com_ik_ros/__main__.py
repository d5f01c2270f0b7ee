"""``python -m nao_com_ik_ros``: the command line (see :mod:`nao_com_ik_ros.cli`)."""
import sys

from .cli import main

sys.exit(main())
