"""Make python/ importable when ddwmr is not installed (pure-Python tests)."""

import importlib.util
import sys
from pathlib import Path

if importlib.util.find_spec("ddwmr") is None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))
