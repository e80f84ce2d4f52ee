"""Makes the ground-side test helpers (gcs_testutil) importable under --import-mode=importlib."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
