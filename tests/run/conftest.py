import sys
from pathlib import Path

# test_ray_executor.py imports ray_test_methods as a top-level module (Ray's workers import it by that
# name through PYTHONPATH): tests/run is a package, so pytest does not put this folder on the path itself.
_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)
