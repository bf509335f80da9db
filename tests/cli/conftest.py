import sys
from pathlib import Path

# tests/cli/test_demos.py shares the demo tests' helpers (tests/demos/demo_helpers.py, a plain module
# beside them, not a package): put that folder on the path before the module is collected, whatever
# the order (tests/cli is collected before tests/demos, and each xdist worker collects on its own).
_DEMOS = str(Path(__file__).resolve().parents[1] / "demos")
if _DEMOS not in sys.path:
    sys.path.insert(0, _DEMOS)
